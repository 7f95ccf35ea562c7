// Status codes, solver settings, the SQP solver over any QP backend, and its results.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>

#include "bindings.hpp"
#include "turboadmm/backends/admm/admm_backend.hpp"
#include "turboadmm/backends/registry.hpp"
#include "turboadmm/io/report.hpp"
#include "turboadmm/solver.hpp"
#include "turboadmm/sqp/sqp.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace turboadmm::python {
namespace {

// An SqpResult with what Python needs beside it: the ADMM info of each SQP iteration
// (empty for centralized backends) and the solved problem, for reports and plots.
struct Result : SqpResult {
  std::vector<AdmmInfo> admm;
  Problem problem;
};

// What a Python observer receives: SolveProgress with the history entry copied (the C++
// pointers live only for the call).
struct Progress : SolveProgress {
  std::optional<SqpIterationInfo> entry;
  explicit Progress(const SolveProgress& p) : SolveProgress(p) {
    if (p.iteration) entry = *p.iteration;
    iteration = nullptr;
    admm = nullptr;
  }
};

// A Python callable as a SolveObserver: called with the GIL (solve() releases it, and the ADMM
// loop calls observers from a team thread); None or ObserverAction.Continue continue,
// ObserverAction.Stop stops, anything else is a TypeError. An exception it raises stops the
// solve and reaches the caller of solve() (the loops rethrow what an observer throws).
ObserverAction call_python(const py::object& observer, const SolveProgress& p) {
  py::gil_scoped_acquire gil;
  return observer_action(observer(Progress(p)));
}

// The front door (turboadmm::Solver). Its observer records the ADMM info of every SQP iteration
// (what reaches Result.admm) and passes each call on to the caller's observer.
class PySolver {
 public:
  // `admm`, when given, is the starting point of an ADMM spec's settings; with a centralized
  // spec it is an error (make_backend), never silently ignored.
  PySolver(const std::string& backend, const SqpSettings& settings, const std::optional<AdmmSettings>& admm)
      : solver_(admm ? std::make_unique<turboadmm::Solver>(backend, *admm, settings)
                     : std::make_unique<turboadmm::Solver>(backend, settings)) {}

  void setup(const Problem& problem) { solver_->setup(problem); }

  void update(std::vector<Vector> x0, std::vector<Matrix> reference) {
    solver_->update(ProblemParameters{std::move(x0), std::move(reference)});
  }

  // Called with the GIL held; released while the solve runs.
  Result solve(const std::optional<Trajectory>& initial_guess, DualStart duals, const py::object& observer) {
    Result r;
    const bool sqp_loop = solver_->outer_loop() == OuterLoop::Sqp;
    const bool user = !observer.is_none();
    if (sqp_loop || user)
      solver_->set_observer([&](const SolveProgress& p) {
        if (sqp_loop && p.admm && p.event == ProgressEvent::OuterIteration) r.admm.push_back(*p.admm);
        return user ? call_python(observer, p) : ObserverAction::Continue;
      });
    std::exception_ptr error;
    {
      py::gil_scoped_release release;
      try {
        static_cast<SqpResult&>(r) = run(initial_guess, duals);
      } catch (...) {
        error = std::current_exception();
      }
      solver_->set_observer({});  // it refers to this call's locals
    }
    if (error) std::rethrow_exception(error);  // with the GIL: a Python error is restored as raised
    if (const AdmmInfo* info = solver_->admm_loop_info()) r.admm = {*info};
    r.problem = solver_->problem();
    return r;
  }

  const SqpSettings& settings() const { return solver_->settings(); }
  const Problem& problem() const { return solver_->problem(); }
  OuterLoop outer_loop() const { return solver_->outer_loop(); }

 private:
  SqpResult run(const std::optional<Trajectory>& initial_guess, DualStart duals) {
    if (duals != DualStart::Zero)
      return solver_->solve(initial_guess ? *initial_guess : reference_trajectory(solver_->problem()), duals);
    return initial_guess ? solver_->solve(*initial_guess) : solver_->solve();
  }

  std::unique_ptr<turboadmm::Solver> solver_;
};

void bind_enums(py::module_& m) {
  py::enum_<Status>(m, "Status", "Outcome of a solve; str() gives the lower-case name used in JSON.")
      .value("Unsolved", Status::Unsolved)
      .value("Solved", Status::Solved)
      .value("Inaccurate", Status::Inaccurate)
      .value("MaxIterations", Status::MaxIterations)
      .value("TimeLimit", Status::TimeLimit)
      .value("Interrupted", Status::Interrupted)
      .value("PrimalInfeasible", Status::PrimalInfeasible)
      .value("LocallyInfeasible", Status::LocallyInfeasible)
      .value("DualInfeasible", Status::DualInfeasible)
      .value("InvalidInput", Status::InvalidInput)
      .value("NumericalFailure", Status::NumericalFailure)
      .def("__str__", [](Status s) { return std::string(to_string(s)); });
  py::enum_<ObserverAction>(m, "ObserverAction", "What an observer tells the solve.")
      .value("Continue", ObserverAction::Continue)
      .value("Stop", ObserverAction::Stop);
  py::enum_<ProgressEvent>(m, "ProgressEvent", "Why an observer is called.")
      .value("OuterIteration", ProgressEvent::OuterIteration)
      .value("AdmmIterations", ProgressEvent::AdmmIterations);
  py::enum_<DualStart>(m, "DualStart", "Where a solve's duals start (the ADMM loop's pair duals).")
      .value("Zero", DualStart::Zero)
      .value("Previous", DualStart::Previous)
      .value("ShiftedPrevious", DualStart::ShiftedPrevious);
  py::enum_<AdmmVariant>(m, "AdmmVariant", "The ablation variants of the ADMM backend.")
      .value("Base", AdmmVariant::Base)
      .value("Hotstart", AdmmVariant::Hotstart)
      .value("Turbo", AdmmVariant::Turbo)
      .def("__str__", [](AdmmVariant v) { return std::string(to_string(v)); });
  py::enum_<OuterLoop>(m, "OuterLoop", "Which loop convexifies the nonconvex problem.")
      .value("Auto", OuterLoop::Auto)
      .value("Sqp", OuterLoop::Sqp)
      .value("Admm", OuterLoop::Admm)
      .def("__str__", [](OuterLoop o) { return std::string(to_string(o)); });
  py::enum_<PairProjection>(m, "PairProjection", "Pair set of the consensus step.")
      .value("HalfSpace", PairProjection::HalfSpace)
      .value("Exact", PairProjection::Exact);
  py::enum_<AgentQpForm>(m, "AgentQpForm").value("Sparse", AgentQpForm::Sparse).value("Condensed", AgentQpForm::Condensed);
  py::enum_<QpoasesPreset>(m, "QpoasesPreset")
      .value("Mpc", QpoasesPreset::Mpc)
      .value("Default", QpoasesPreset::Default)
      .value("Reliable", QpoasesPreset::Reliable);
}

void bind_settings(py::module_& m) {
  py::class_<LinearizationOptions>(m, "LinearizationOptions")
      .def(init_from_keywords<LinearizationOptions>())
      .def_readwrite("tie_break_distance", &LinearizationOptions::tie_break_distance)
      .def_readwrite("tie_break_fraction", &LinearizationOptions::tie_break_fraction)
      .def_readwrite("tie_break_tolerance", &LinearizationOptions::tie_break_tolerance);
  py::class_<AdmmLoopSettings>(m, "AdmmLoopSettings", "Settings of the re-linearizing ADMM outer loop.")
      .def(init_from_keywords<AdmmLoopSettings>())
      .def_readwrite("relinearize_every", &AdmmLoopSettings::relinearize_every)
      .def_readwrite("anderson_memory", &AdmmLoopSettings::anderson_memory)
      .def_readwrite("max_iterations", &AdmmLoopSettings::max_iterations)
      .def_readwrite("stationarity_tolerance", &AdmmLoopSettings::stationarity_tolerance)
      .def_readwrite("stationarity_tolerance_rel", &AdmmLoopSettings::stationarity_tolerance_rel)
      .def_readwrite("pair_join_distance", &AdmmLoopSettings::pair_join_distance)
      .def_readwrite("pair_leave_distance", &AdmmLoopSettings::pair_leave_distance)
      .def_readwrite("exclude_unreachable_copies", &AdmmLoopSettings::exclude_unreachable_copies)
      .def_readwrite("rest_fallback", &AdmmLoopSettings::rest_fallback)
      .def_readwrite("obstacle_warm_start", &AdmmLoopSettings::obstacle_warm_start)
      .def_readwrite("polish", &AdmmLoopSettings::polish)
      .def_readwrite("polish_after_stall", &AdmmLoopSettings::polish_after_stall)
      .def_readwrite("polish_residual", &AdmmLoopSettings::polish_residual)
      .def_readwrite("polish_rounds", &AdmmLoopSettings::polish_rounds)
      .def("validate", &AdmmLoopSettings::validate);
  py::class_<SqpSettings>(m, "SqpSettings", "Outer-loop settings (keyword arguments; C++ defaults for the rest).")
      .def(init_from_keywords<SqpSettings>())
      .def_readwrite("outer", &SqpSettings::outer)
      .def_readwrite("admm_loop", &SqpSettings::admm_loop)
      .def_readwrite("max_iterations", &SqpSettings::max_iterations)
      .def_readwrite("objective_tolerance", &SqpSettings::objective_tolerance)
      .def_readwrite("collision_tolerance", &SqpSettings::collision_tolerance)
      .def_readwrite("linearization", &SqpSettings::linearization)
      .def_readwrite("reference_tie_break", &SqpSettings::reference_tie_break)
      .def_readwrite("bound_tolerance", &SqpSettings::bound_tolerance)
      .def_readwrite("dynamics_tolerance", &SqpSettings::dynamics_tolerance)
      .def_readwrite("memory_limit_bytes", &SqpSettings::memory_limit_bytes)
      .def_readwrite("time_limit_s", &SqpSettings::time_limit_s)
      .def_readwrite("observe_every", &SqpSettings::observe_every)
      .def_readwrite("between_samples", &SqpSettings::between_samples)
      .def_readwrite("elastic_weight", &SqpSettings::elastic_weight)
      .def_readwrite("elastic_weight_max", &SqpSettings::elastic_weight_max)
      .def_readwrite("elastic_growth", &SqpSettings::elastic_growth)
      .def("validate", &SqpSettings::validate, "Raises InvalidInputError on a bad value.");
  py::class_<AgentQpOptions>(m, "AgentQpOptions", "qpOASES options of the per-agent QPs.")
      .def(init_from_keywords<AgentQpOptions>())
      .def_readwrite("form", &AgentQpOptions::form)
      .def_readwrite("preset", &AgentQpOptions::preset)
      .def_readwrite("init_max_iterations", &AgentQpOptions::init_max_iterations)
      .def_readwrite("hotstart_max_iterations", &AgentQpOptions::hotstart_max_iterations)
      .def_readwrite("working_set_maps", &AgentQpOptions::working_set_maps)
      .def_readwrite("predicted_working_sets", &AgentQpOptions::predicted_working_sets)
      .def_readwrite("dual_active_set", &AgentQpOptions::dual_active_set);
  py::class_<AdmmSettings>(m, "AdmmSettings", "TurboADMM settings (keyword arguments; C++ defaults for the rest).")
      .def(init_from_keywords<AdmmSettings>())
      .def_readwrite("variant", &AdmmSettings::variant)
      .def_readwrite("rho", &AdmmSettings::rho)
      .def_readwrite("over_relaxation", &AdmmSettings::over_relaxation)
      .def_readwrite("eps_abs", &AdmmSettings::eps_abs)
      .def_readwrite("eps_rel", &AdmmSettings::eps_rel)
      .def_readwrite("max_iterations", &AdmmSettings::max_iterations)
      .def_readwrite("time_limit_s", &AdmmSettings::time_limit_s)
      .def_readwrite("threads", &AdmmSettings::threads)
      .def_readwrite("projection", &AdmmSettings::projection)
      .def_readwrite("collision_margin", &AdmmSettings::collision_margin)
      .def_readwrite("carry_over", &AdmmSettings::carry_over)
      .def_readwrite("working_set_reuse", &AdmmSettings::working_set_reuse)
      .def_readwrite("riccati_shortcut", &AdmmSettings::riccati_shortcut)
      .def_readwrite("record_history", &AdmmSettings::record_history)
      .def_readwrite("qp", &AdmmSettings::qp)
      .def("margin", &AdmmSettings::margin, "position_dim"_a)
      .def("validate", &AdmmSettings::validate, "Raises InvalidInputError on a bad value.");
}

void bind_infos(py::module_& m) {
  py::class_<QpSolveInfo>(m, "QpSolveInfo", "What one QP solve (one SQP iteration) did.")
      .def_readonly("status", &QpSolveInfo::status)
      .def_readonly("solver_status", &QpSolveInfo::solver_status)
      .def_readonly("iterations", &QpSolveInfo::iterations)
      .def_readonly("setup_time_s", &QpSolveInfo::setup_time_s)
      .def_readonly("solve_time_s", &QpSolveInfo::solve_time_s)
      .def_readonly("primal_residual", &QpSolveInfo::primal_residual)
      .def_readonly("dual_residual", &QpSolveInfo::dual_residual)
      .def_readonly("objective", &QpSolveInfo::objective)
      .def_readonly("inner_iterations", &QpSolveInfo::inner_iterations)
      .def_readonly("hotstart_fallbacks", &QpSolveInfo::hotstart_fallbacks);
  py::class_<SqpIterationInfo>(m, "SqpIterationInfo", "One SQP iteration.")
      .def_readonly("iteration", &SqpIterationInfo::iteration)
      .def_readonly("objective", &SqpIterationInfo::objective)
      .def_readonly("objective_change", &SqpIterationInfo::objective_change)
      .def_readonly("min_separation", &SqpIterationInfo::min_separation)
      .def_readonly("max_violation", &SqpIterationInfo::max_violation)
      .def_readonly("tie_breaks", &SqpIterationInfo::tie_breaks)
      .def_readonly("elastic_weight", &SqpIterationInfo::elastic_weight)
      .def_readonly("linearization_clearance", &SqpIterationInfo::linearization_clearance)
      .def_readonly("min_clearance", &SqpIterationInfo::min_clearance)
      .def_readonly("qp", &SqpIterationInfo::qp)
      .def_readonly("qp_wall_time_s", &SqpIterationInfo::qp_wall_time_s);
  py::class_<Progress>(m, "SolveProgress", "What an observer sees: the solve so far and its current iterate.")
      .def_readonly("event", &Progress::event)
      .def_readonly("loop", &Progress::loop)
      .def_readonly("outer_iteration", &Progress::outer_iteration)
      .def_readonly("admm_iterations", &Progress::admm_iterations)
      .def_readonly("elapsed_s", &Progress::elapsed_s)
      .def_readonly("objective", &Progress::objective)
      .def_readonly("objective_change", &Progress::objective_change)
      .def_readonly("min_separation", &Progress::min_separation)
      .def_readonly("min_clearance", &Progress::min_clearance)
      .def_readonly("max_violation", &Progress::max_violation)
      .def_readonly("primal_residual", &Progress::primal_residual)
      .def_readonly("dual_residual", &Progress::dual_residual)
      .def_readonly("elastic_weight", &Progress::elastic_weight)
      .def_readonly("iteration", &Progress::entry, "The history entry just added (OuterIteration), else None.");
  py::class_<AdmmIterationRecord>(m, "AdmmIterationRecord")
      .def_readonly("primal_residual", &AdmmIterationRecord::primal_residual)
      .def_readonly("dual_residual", &AdmmIterationRecord::dual_residual)
      .def_readonly("qp_iterations", &AdmmIterationRecord::qp_iterations)
      .def_readonly("maps_built", &AdmmIterationRecord::maps_built);
  py::class_<AdmmInfo>(m, "AdmmInfo", "What the ADMM backend did in one SQP iteration.")
      .def_readonly("status", &AdmmInfo::status)
      .def_readonly("message", &AdmmInfo::message)
      .def_readonly("iterations", &AdmmInfo::iterations)
      .def_readonly("qp_iterations", &AdmmInfo::qp_iterations)
      .def_readonly("hotstart_fallbacks", &AdmmInfo::hotstart_fallbacks)
      .def_readonly("riccati_solutions", &AdmmInfo::riccati_solutions)
      .def_readonly("working_set_solutions", &AdmmInfo::working_set_solutions)
      .def_readonly("carried_over", &AdmmInfo::carried_over)
      .def_readonly("primal_residual", &AdmmInfo::primal_residual)
      .def_readonly("dual_residual", &AdmmInfo::dual_residual)
      .def_readonly("primal_tolerance", &AdmmInfo::primal_tolerance)
      .def_readonly("dual_tolerance", &AdmmInfo::dual_tolerance)
      .def_readonly("threads", &AdmmInfo::threads)
      .def_readonly("agent_time_s", &AdmmInfo::agent_time_s)
      .def_readonly("pair_time_s", &AdmmInfo::pair_time_s)
      .def_readonly("residual_time_s", &AdmmInfo::residual_time_s)
      .def_readonly("total_time_s", &AdmmInfo::total_time_s)
      .def_readonly("max_shortfall", &AdmmInfo::max_shortfall)
      .def_readonly("relinearizations", &AdmmInfo::relinearizations)
      .def_readonly("anderson_rejections", &AdmmInfo::anderson_rejections)
      .def_readonly("copy_changes", &AdmmInfo::copy_changes)
      .def_readonly("active_copies", &AdmmInfo::active_copies)
      .def_readonly("unreachable_copies", &AdmmInfo::unreachable_copies)
      .def_readonly("polish_attempts", &AdmmInfo::polish_attempts)
      .def_readonly("polish_rounds", &AdmmInfo::polish_rounds)
      .def_readonly("polished", &AdmmInfo::polished)
      .def_readonly("history", &AdmmInfo::history, "Residuals per ADMM iteration (when record_history).");
}

void bind_result(py::module_& m) {
  py::class_<Result>(m, "Result", "The outcome of Solver.solve(): status, trajectory, measures, history.")
      .def_readonly("status", &Result::status)
      .def_property_readonly("solved", [](const Result& r) { return is_solved(r.status); })
      .def_readonly("message", &Result::message)
      .def_readonly("backend", &Result::backend)
      .def_readonly("trajectory", &Result::trajectory)
      .def_readonly("iterations", &Result::iterations)
      .def_readonly("outer", &Result::outer, "The loop that ran.")
      .def_readonly("objective", &Result::objective)
      .def_readonly("min_separation", &Result::min_separation)
      .def_readonly("mean_terminal_error", &Result::mean_terminal_error)
      .def_readonly("dynamics_residual", &Result::dynamics_residual)
      .def_readonly("bound_violation", &Result::bound_violation)
      .def_property_readonly(
          "warnings",
          [](const Result& r) {
            std::vector<std::string> out;
            for (const Diagnostic& w : r.warnings) out.push_back(w.to_string());
            return out;
          },
          "Ill-conditioning warnings of the problem ('field: message'), from setup.")
      .def_readonly("solve_time_s", &Result::solve_time_s)
      .def_readonly("setup_time_s", &Result::setup_time_s)
      .def_readonly("qp_time_s", &Result::qp_time_s)
      .def_readonly("history", &Result::history, "One SqpIterationInfo per SQP iteration.")
      .def_readonly("admm", &Result::admm, "One AdmmInfo per SQP iteration (ADMM backends; else empty).")
      .def_readonly("problem", &Result::problem, "The problem that was solved.")
      .def("summary", [](const Result& r) { return result_summary(r.problem, r); }, "The CLI's summary text.")
      .def("history_table", [](const Result& r) { return history_table(r); }, "One line per SQP iteration.")
      .def("to_json", [](const Result& r, bool with_trajectories) { return result_to_json(r.problem, r, with_trajectories); },
           "with_trajectories"_a = true, "The CLI's --json text.")
      .def("__repr__", [](const Result& r) {
        return "Result(status=" + std::string(to_string(r.status)) + ", backend='" + r.backend +
               "', iterations=" + std::to_string(r.iterations) + ", objective=" +
               py::repr(py::float_(r.objective)).cast<std::string>() + ")";
      });
}

void bind_solver_class(py::module_& m) {
  py::class_<PySolver>(m, "Solver",
                     "The solver: a name of backend_names() or a spec 'name:key=value:...' "
                     "(e.g. 'osqp:eps_abs=1e-5', keys: backend_option_keys(name)); settings.outer picks the outer "
                     "loop (auto: the re-linearizing ADMM loop for ADMM backends, the SQP loop otherwise). Raises "
                     "InvalidInputError for an unknown backend, option or bad settings; SolverUnavailableError "
                     "from setup() when the backend cannot run here (MOSEK without a licence).")
      .def(py::init<const std::string&, const SqpSettings&, const std::optional<AdmmSettings>&>(), "backend"_a = "turbo",
           "settings"_a = SqpSettings{}, "admm"_a = py::none())
      .def("setup", &PySolver::setup, "problem"_a, py::call_guard<py::gil_scoped_release>(),
           "Validates (raises InvalidInputError naming the field) and sets up the backend.")
      .def("update", &PySolver::update, "x0"_a = std::vector<Vector>{}, "reference"_a = std::vector<Matrix>{},
           py::call_guard<py::gil_scoped_release>(),
           "A control step: new starts x0 (one n-vector per agent) and/or references (one n × (T+1) array per "
           "agent; an empty list keeps them), the same structure. Keeps the backend's factorizations and working "
           "sets where it can (the ADMM solvers: all of them). Raises InvalidInputError naming the entry "
           "(nothing changes then), or before setup().")
      .def("solve", &PySolver::solve, "initial_guess"_a = py::none(), "duals"_a = DualStart::Zero,
           "observer"_a = py::none(),
           "Solves from the reference trajectory, or from initial_guess; duals (ADMM loop): DualStart.Zero, "
           "Previous or ShiftedPrevious (the receding-horizon step after shift_trajectory). observer: a "
           "callable taking a SolveProgress, called after every outer iteration (and every "
           "settings.observe_every ADMM iterations of the ADMM loop); it returns None to go on or "
           "ObserverAction.Stop to stop (status interrupted, the best checked iterate); what it raises, "
           "solve() raises.")
      .def_property_readonly("settings", &PySolver::settings)
      .def_property_readonly("problem", &PySolver::problem)
      .def_property_readonly("outer_loop", &PySolver::outer_loop, "The loop that runs (sqp or admm).");
  m.def("backend_names", &backend_names, "Names accepted by Solver(backend=...).");
  m.def("backend_option_keys", &backend_option_keys, "solver"_a,
        "The keys a spec 'solver:key=value' accepts; raises InvalidInputError for an unknown solver.");
}

void bind_registry(py::module_& m) {
  py::enum_<BackendKind>(m, "BackendKind", "ADMM decomposition or one centralized solver.")
      .value("Admm", BackendKind::Admm)
      .value("Centralized", BackendKind::Centralized)
      .def("__str__", [](BackendKind k) { return std::string(to_string(k)); });
  py::class_<BackendOption>(m, "BackendOption", "One key of a solver spec: its default and a line of help.")
      .def_readonly("key", &BackendOption::key)
      .def_readonly("default", &BackendOption::default_value)
      .def_readonly("help", &BackendOption::help)
      .def("__repr__", [](const BackendOption& o) { return "BackendOption('" + o.key + "', default='" + o.default_value + "')"; });
  py::class_<BackendAvailability>(m, "BackendAvailability", "Whether a backend can run here, and why not.")
      .def_readonly("available", &BackendAvailability::available)
      .def_readonly("reason", &BackendAvailability::reason)
      .def("__bool__", [](const BackendAvailability& a) { return a.available; });
  py::class_<BackendInfo>(m, "BackendInfo", "A registered backend: name, kind, description and spec options.")
      .def_readonly("name", &BackendInfo::name)
      .def_readonly("kind", &BackendInfo::kind)
      .def_readonly("description", &BackendInfo::description)
      .def_readonly("options", &BackendInfo::options)
      .def("availability", [](const BackendInfo& b) { return backend_availability(b.name); },
           "Whether it can run here (MOSEK needs its library and a licence).")
      .def("__repr__", [](const BackendInfo& b) { return "BackendInfo('" + b.name + "', " + to_string(b.kind) + ")"; });
  m.def("backend_infos", &backend_infos, "The backend registry, in display order.");
  m.def("backend_info", &backend_info, "name"_a, py::return_value_policy::reference,
        "The registry entry of one backend; raises InvalidInputError for an unknown name.");
}

}  // namespace

void bind_solver(py::module_& m) {
  bind_enums(m);
  bind_settings(m);
  bind_infos(m);
  bind_result(m);
  bind_solver_class(m);
  bind_registry(m);
}

}  // namespace turboadmm::python
