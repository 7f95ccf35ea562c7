// Closed-loop MPC from Python: MpcSettings, MpcSimulation and what a run records.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "turboadmm/io/report.hpp"
#include "turboadmm/mpc/mpc_simulation.hpp"
#include "turboadmm/mpc/warm_start.hpp"
#include "turboadmm/problem/between_samples.hpp"

namespace turboadmm::python {

namespace py = pybind11;
using namespace pybind11::literals;

void bind_mpc(py::module_& m) {
  py::class_<MpcSettings>(m, "MpcSettings", "Closed-loop settings (keyword arguments; C++ defaults for the rest).")
      .def(init_from_keywords<MpcSettings>())
      .def_readwrite("steps", &MpcSettings::steps)
      .def_readwrite("disturbance", &MpcSettings::disturbance)
      .def_readwrite("seed", &MpcSettings::seed)
      .def_readwrite("shift_references", &MpcSettings::shift_references)
      .def_readwrite("duals", &MpcSettings::duals)
      .def_readwrite("goal_tolerance", &MpcSettings::goal_tolerance)
      .def_readwrite("first_solve_time_limit_s", &MpcSettings::first_solve_time_limit_s)
      .def_readwrite("admm_iteration_budget", &MpcSettings::admm_iteration_budget)
      .def_readwrite("safety_margin", &MpcSettings::safety_margin)
      .def_readwrite("model_mismatch", &MpcSettings::model_mismatch)
      .def_readwrite("goal_events", &MpcSettings::goal_events)
      .def_readwrite("replan_tails", &MpcSettings::replan_tails);
  py::class_<MpcGoalEvent>(m, "MpcGoalEvent", "From `step` on, agent `agent` goes to `goal` (n states or d_p positions).")
      .def(init_from_keywords<MpcGoalEvent>())
      .def_readwrite("step", &MpcGoalEvent::step)
      .def_readwrite("agent", &MpcGoalEvent::agent)
      .def_readwrite("goal", &MpcGoalEvent::goal);
  py::class_<MpcStepRecord>(m, "MpcStepRecord", "One control step: the solve's status, time, iterations, separations.")
      .def_readonly("step", &MpcStepRecord::step)
      .def_readonly("status", &MpcStepRecord::status)
      .def_readonly("message", &MpcStepRecord::message)
      .def_readonly("fallback", &MpcStepRecord::fallback)
      .def_readonly("step_time_s", &MpcStepRecord::step_time_s)
      .def_readonly("outer_iterations", &MpcStepRecord::outer_iterations)
      .def_readonly("admm_iterations", &MpcStepRecord::admm_iterations)
      .def_readonly("min_separation", &MpcStepRecord::min_separation)
      .def_readonly("min_clearance", &MpcStepRecord::min_clearance)
      .def_readonly("between_min_separation", &MpcStepRecord::between_min_separation)
      .def_readonly("between_min_clearance", &MpcStepRecord::between_min_clearance)
      .def_readonly("plan_min_separation", &MpcStepRecord::plan_min_separation)
      .def_readonly("plan_min_clearance", &MpcStepRecord::plan_min_clearance);
  py::class_<MpcSummary>(m, "MpcSummary", "A closed-loop run at a glance, recomputed from the plant's states.")
      .def_readonly("steps", &MpcSummary::steps)
      .def_readonly("solved_steps", &MpcSummary::solved_steps)
      .def_readonly("fallbacks", &MpcSummary::fallbacks)
      .def_readonly("time_limited_steps", &MpcSummary::time_limited_steps)
      .def_readonly("interrupted", &MpcSummary::interrupted)
      .def_readonly("first_step_time_s", &MpcSummary::first_step_time_s)
      .def_readonly("median_step_time_s", &MpcSummary::median_step_time_s)
      .def_readonly("p99_step_time_s", &MpcSummary::p99_step_time_s)
      .def_readonly("max_step_time_s", &MpcSummary::max_step_time_s)
      .def_readonly("control_rate_hz", &MpcSummary::control_rate_hz)
      .def_readonly("collisions", &MpcSummary::collisions)
      .def_readonly("min_separation", &MpcSummary::min_separation)
      .def_readonly("min_clearance", &MpcSummary::min_clearance)
      .def_readonly("collisions_between", &MpcSummary::collisions_between)
      .def_readonly("min_separation_between", &MpcSummary::min_separation_between)
      .def_readonly("min_clearance_between", &MpcSummary::min_clearance_between)
      .def_readonly("between_exact", &MpcSummary::between_exact)
      .def_readonly("goals_reached", &MpcSummary::goals_reached)
      .def_readonly("agents", &MpcSummary::agents);
  py::class_<MpcResult>(m, "MpcResult", "steps (one record each), executed (the plant's Trajectory), summary.")
      .def_readonly("steps", &MpcResult::steps)
      .def_readonly("executed", &MpcResult::executed)
      .def_readonly("summary", &MpcResult::summary)
      .def("summary_text", &mpc_summary_text)
      .def("to_json", [](const MpcResult& r, const Problem& p) { return mpc_result_to_json(p, r); }, "problem"_a);
  py::class_<MpcSimulation>(m, "MpcSimulation",
                            "Closed-loop MPC on the problem's own plant: per step update() with the plant's state and "
                            "the references one step on, a warm solve, the first inputs applied (a step that is not "
                            "solved applies the previous plan's next input: a fallback).")
      .def(py::init<std::string, SqpSettings, MpcSettings>(), "backend"_a = "turbo", "settings"_a = SqpSettings{},
           "mpc"_a = MpcSettings{})
      .def(
          "run",
          [](const MpcSimulation& sim, const Problem& problem, const py::object& observer) {
            MpcStepObserver step_observer;
            if (!observer.is_none())
              step_observer = [&observer](const MpcStepRecord& record) {
                py::gil_scoped_acquire gil;
                return observer_action(observer(record));
              };
            py::gil_scoped_release release;
            return sim.run(problem, step_observer);
          },
          "problem"_a, "observer"_a = py::none(),
          "Runs the closed loop. observer: a callable taking each step's MpcStepRecord as it ends; "
          "ObserverAction.Stop ends the run (summary.interrupted), what it raises run() raises.")
      .def_property_readonly("spec", &MpcSimulation::spec, "The planner's solver spec (with the safety margin).");
  py::class_<BetweenSamples>(m, "BetweenSamples", "Closest approach between the samples; exact for double integrators.")
      .def_readonly("closest", &BetweenSamples::closest)
      .def_readonly("exact", &BetweenSamples::exact);
  m.def("min_separation_between_samples", &min_separation_between_samples, "problem"_a, "trajectory"_a,
        "subsamples"_a = 10);
  m.def("double_integrator_dt", &double_integrator_dt, "agent"_a);
  m.def("replan_free_tails", &replan_free_tails, "problem"_a, "guess"_a, "contact_distance"_a = 0.0,
        "The receding-horizon warm start past the shift: each agent's columns after its last sample within "
        "contact_distance (0: 1.25·d_safe) of another agent re-planned by its own tracking LQR for the problem's "
        "x0 and references (inputs clipped to the box); a re-plan that comes within contact_distance of another "
        "agent is undone (both keep the guess). Call it after "
        "update(), on shift_trajectory's result.");
}

}  // namespace turboadmm::python
