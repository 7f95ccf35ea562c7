#include "turboadmm/mpc/mpc_simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include <Eigen/QR>

#include "sqp/outer_loop_common.hpp"
#include "turboadmm/backends/registry.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/mpc/warm_start.hpp"
#include "turboadmm/solver.hpp"

namespace turboadmm {

namespace {

void require_finite_nonnegative(double x, const char* field) {
  if (!(x >= 0.0) || !std::isfinite(x)) throw InvalidInputError(field, "must be finite and >= 0");
}

// `spec` with collision_margin = margin (MpcSettings::safety_margin); the spec itself unchanged at 0.
std::string spec_with_safety_margin(const std::string& spec, double margin) {
  if (margin == 0.0) return spec;
  BackendSpec parsed = parse_backend_spec(spec);
  const std::vector<std::string> keys = backend_option_keys(parsed.solver);
  if (std::find(keys.begin(), keys.end(), "collision_margin") == keys.end())
    throw InvalidInputError("mpc.safety_margin", "needs a solver whose spec has collision_margin (turbo, hotstart, "
                                                 "base, osqp), not " + parsed.solver);
  for (const auto& [key, value] : parsed.options)
    if (key == "collision_margin")
      throw InvalidInputError("mpc.safety_margin", "the spec sets collision_margin=" + value + " already: give one");
  std::ostringstream m;
  m.precision(17);
  m << margin;
  parsed.options.emplace_back("collision_margin", m.str());
  return to_string(parsed);
}

}  // namespace

void MpcSettings::validate() const {
  if (steps < 1 || steps > 1000000) throw InvalidInputError("mpc.steps", "must be in [1, 1000000]");
  require_finite_nonnegative(disturbance, "mpc.disturbance");
  if (!(goal_tolerance > 0.0) || !std::isfinite(goal_tolerance))
    throw InvalidInputError("mpc.goal_tolerance", "must be finite and > 0");
  if (!(first_solve_time_limit_s > 0.0)) throw InvalidInputError("mpc.first_solve_time_limit_s", "must be > 0 (inf: none)");
  if (admm_iteration_budget < 0) throw InvalidInputError("mpc.admm_iteration_budget", "must be >= 0 (0: none)");
  require_finite_nonnegative(safety_margin, "mpc.safety_margin");
  require_finite_nonnegative(model_mismatch, "mpc.model_mismatch");
  if (model_mismatch >= 1.0) throw InvalidInputError("mpc.model_mismatch", "must be < 1 (a relative input gain error)");
  for (size_t k = 0; k < goal_events.size(); ++k) {
    const MpcGoalEvent& e = goal_events[k];
    const std::string field = "mpc.goal_events[" + std::to_string(k) + "]";
    if (e.step < 0 || e.step >= steps) throw InvalidInputError(field + ".step", "must be in [0, steps)");
    if (!e.goal.allFinite()) throw InvalidInputError(field + ".goal", "all entries must be finite");
  }
}

MpcSimulation::MpcSimulation(std::string spec, SqpSettings settings, MpcSettings mpc)
    : spec_(std::move(spec)), settings_(std::move(settings)), mpc_(std::move(mpc)) {
  mpc_.validate();
  settings_.validate();
  spec_ = spec_with_safety_margin(spec_, mpc_.safety_margin);
}

namespace {

// The goal events' references (n × (T+1), the goal at every sample), checked against the
// problem: agent index and the goal's size (n state entries, or d_p positions: x = C⁺ p).
std::vector<Matrix> goal_references(const Problem& p, const std::vector<MpcGoalEvent>& events) {
  std::vector<Matrix> refs;
  for (size_t k = 0; k < events.size(); ++k) {
    const MpcGoalEvent& e = events[k];
    const std::string field = "mpc.goal_events[" + std::to_string(k) + "]";
    if (e.agent < 0 || e.agent >= p.num_agents())
      throw InvalidInputError(field + ".agent", "must be in [0, " + std::to_string(p.num_agents()) + ")");
    const AgentModel& a = p.agents[e.agent];
    Vector state;
    if (e.goal.size() == a.state_dim()) {
      state = e.goal;
    } else if (e.goal.size() == a.C.rows()) {
      state = a.C.completeOrthogonalDecomposition().pseudoInverse() * e.goal;
    } else {
      throw InvalidInputError(field + ".goal", std::to_string(a.state_dim()) + " state or " +
                                                   std::to_string(a.C.rows()) + " position entries expected, got " +
                                                   std::to_string(e.goal.size()));
    }
    refs.push_back(state.replicate(1, p.horizon + 1));
  }
  return refs;
}

// One step on: the references advanced (column t ← t + 1, the last held).
void advance(std::vector<Matrix>& refs, int horizon) {
  for (Matrix& r : refs) {
    const Matrix next = r.rightCols(horizon);
    r.leftCols(horizon) = next;
  }
}

// The plant's pairs at its current states: the smallest distance and how many are below `limit`.
struct PlantSample {
  double closest = std::numeric_limits<double>::infinity();    // distance of the least-clearance pair
  double clearance = std::numeric_limits<double>::infinity();  // distance − pair distance, least
  int close_pairs = 0;                                         // clearance < −tolerance
};

PlantSample sample_pairs(const Problem& p, const std::vector<Vector>& x, double tolerance) {
  PlantSample s;
  for (const AgentPair& e : p.pairs) {
    const double d = (p.agents[e.i].C * x[e.i] - p.agents[e.j].C * x[e.j]).norm();
    const double clearance = d - p.pair_distance(e);
    if (clearance < s.clearance) s.clearance = clearance, s.closest = d;
    s.close_pairs += clearance < -tolerance;
  }
  return s;
}

double percentile(std::vector<double> v, double q) {  // nearest rank
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t k = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<size_t>(k, 1, v.size()) - 1];
}

// The closed loop's state: the solver, the plant (its states, its input matrices) and the records.
class ClosedLoop {
 public:
  ClosedLoop(const std::string& spec, const SqpSettings& settings, const MpcSettings& mpc, const Problem& problem)
      : settings_(settings),
        mpc_(mpc),
        problem_(problem),
        goal_refs_(goal_references(problem, mpc.goal_events)),
        solver_(spec, settings),
        replanner_(problem),
        noise_rng_(mpc.seed),
        noise_(0.0, mpc.disturbance),
        collision_tolerance_(settings.collision_tolerance) {
    const int N = problem.num_agents();
    for (const AgentModel& a : problem.agents) {
      refs_.push_back(a.reference);
      goals_.push_back(a.C * a.reference.col(problem.horizon));
      x_.push_back(a.x0);
      out_.executed.states.push_back(Matrix(a.state_dim(), mpc.steps + 1));
      out_.executed.inputs.push_back(Matrix(a.input_dim(), mpc.steps));
      out_.executed.states.back().col(0) = a.x0;
    }
    plant_B_ = plant_input_matrices(problem, mpc);
    interval_.states.resize(static_cast<size_t>(N));
    interval_.inputs.resize(static_cast<size_t>(N));
    apply_goal_events(0);
    Problem first = problem;
    for (int i = 0; i < N; ++i) first.agents[i].reference = refs_[i];
    solver_.setup(first);
    admm_loop_ = solver_.outer_loop() == OuterLoop::Admm;
    if (mpc.admm_iteration_budget > 0 && !admm_loop_)
      throw InvalidInputError("mpc.admm_iteration_budget", "applies to the ADMM outer loop, not the SQP loop");
    const PlantSample start = sample_pairs(problem, x_, collision_tolerance_);
    start_separation_ = start.closest;
    start_clearance_ = start.clearance;
    out_.steps.reserve(static_cast<size_t>(mpc.steps));
  }

  MpcResult run(const MpcStepObserver& observer) {
    bool interrupted = false;
    for (int k = 0; k < mpc_.steps && !interrupted; ++k) {
      MpcStepRecord rec = plan(k);
      move_plant(k, rec);
      out_.steps.push_back(std::move(rec));
      interrupted = observer && observer(out_.steps.back()) == ObserverAction::Stop;
    }
    const int done = static_cast<int>(out_.steps.size());
    for (int i = 0; i < problem_.num_agents(); ++i) {
      out_.executed.states[i].conservativeResize(Eigen::NoChange, done + 1);
      out_.executed.inputs[i].conservativeResize(Eigen::NoChange, done);
    }
    out_.summary = summarize();
    out_.summary.interrupted = interrupted;
    return std::move(out_);
  }

 private:
  static std::vector<Matrix> plant_input_matrices(const Problem& p, const MpcSettings& mpc) {
    std::vector<Matrix> B;
    std::mt19937_64 rng(mpc.seed ^ 0x9e3779b97f4a7c15ull);  // a stream apart from the disturbance's
    std::uniform_real_distribution<double> gain(-mpc.model_mismatch, mpc.model_mismatch);
    for (const AgentModel& a : p.agents) B.push_back(mpc.model_mismatch > 0.0 ? (1.0 + gain(rng)) * a.B : a.B);
    return B;
  }

  void apply_goal_events(int k) {
    for (size_t e = 0; e < mpc_.goal_events.size(); ++e) {
      const MpcGoalEvent& event = mpc_.goal_events[e];
      if (event.step != k) continue;
      refs_[event.agent] = goal_refs_[e];
      goals_[event.agent] = problem_.agents[event.agent].C * goal_refs_[e].col(0);
    }
  }

  // The settings of step k's solve: the first's time limit, then the steps' own and the budget.
  SqpSettings step_settings(int k) const {
    SqpSettings s = settings_;
    if (k == 0) {
      s.time_limit_s = mpc_.first_solve_time_limit_s;
    } else if (mpc_.admm_iteration_budget > 0) {
      s.admm_loop.max_iterations = mpc_.admm_iteration_budget;
    }
    return s;
  }

  SqpResult solve(int k) {
    if (k <= 1) solver_.update_settings(step_settings(k));
    if (k == 0) return solver_.solve();
    if (mpc_.shift_references) advance(refs_, problem_.horizon);
    apply_goal_events(k);
    solver_.update(ProblemParameters{x_, refs_});
    // plan_ stays as shifted: a fallback applies its inputs.
    const DualStart duals = admm_loop_ ? mpc_.duals : DualStart::Zero;
    if (!mpc_.replan_tails) return solver_.solve(plan_, duals);
    const double contact = kTailContactFactor * (problem_.max_pair_distance() + mpc_.safety_margin);
    return solver_.solve(replanner_.replan(solver_.problem(), plan_, contact), duals);
  }

  // Step k's solve, and the plan the plant follows from it.
  MpcStepRecord plan(int k) {
    MpcStepRecord rec;
    rec.step = k;
    const auto t0 = std::chrono::steady_clock::now();
    SqpResult r;
    try {
      r = solve(k);
    } catch (const InvalidInputError& e) {  // e.g. a disturbance pushed two agents within d_safe
      r.status = Status::InvalidInput;
      r.message = e.what();
    }
    rec.step_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rec.status = r.status;
    rec.outer_iterations = r.iterations;
    if (admm_loop_ && solver_.admm_loop_info() != nullptr) rec.admm_iterations = solver_.admm_loop_info()->iterations;
    // Stopped early (time limit, iteration budget) with a plan that passes the checks: followed.
    const bool stopped_early = r.status == Status::TimeLimit || r.status == Status::MaxIterations;
    const bool checked = stopped_early && !r.trajectory.empty() &&
                         detail::solution_check_failure(solver_.problem(), settings_, r.trajectory).empty();
    rec.fallback = !(r.status == Status::Solved || checked);
    time_limited_ += checked;
    if (r.status != Status::Solved) rec.message = r.message;
    if (rec.fallback) {
      if (plan_.empty()) plan_ = reference_trajectory(solver_.problem());  // nothing better: zero inputs
    } else {
      plan_ = std::move(r.trajectory);
      rec.plan_min_separation = r.min_separation.distance;
      rec.plan_min_clearance = r.min_separation.clearance();
    }
    return rec;
  }

  // The plant applies the plan's first inputs (its own B, plus the disturbance); its
  // separation at the new samples and between them is measured; the plan shifts one step.
  void move_plant(int k, MpcStepRecord& rec) {
    const int N = problem_.num_agents();
    for (int i = 0; i < N; ++i) {
      const Vector u = plan_.inputs[i].col(0);
      Vector next = problem_.agents[i].A * x_[i] + plant_B_[i] * u;
      if (mpc_.disturbance > 0.0)
        for (Eigen::Index j = 0; j < next.size(); ++j) next[j] += noise_(noise_rng_);
      x_[i] = next;
      out_.executed.inputs[i].col(k) = u;
      out_.executed.states[i].col(k + 1) = x_[i];
    }
    const PlantSample sample = sample_pairs(problem_, x_, collision_tolerance_);
    rec.min_separation = sample.closest;
    rec.min_clearance = sample.clearance;
    collisions_ += sample.close_pairs;
    for (int i = 0; i < N; ++i) {
      interval_.states[i] = out_.executed.states[i].middleCols(k, 2);
      interval_.inputs[i] = out_.executed.inputs[i].col(k);
    }
    // Between the samples along the model's motion of the applied input (the disturbance acts at
    // the samples; a mismatched B moves the plant a little off this curve, by the same fraction).
    const Separation between = min_separation_between_samples(problem_, interval_).closest;
    rec.between_min_separation = between.distance;
    rec.between_min_clearance = between.clearance();
    plan_ = shift_trajectory(solver_.problem(), plan_);
  }

  MpcSummary summarize() const {
    MpcSummary s;
    s.steps = static_cast<int>(out_.steps.size());
    s.agents = problem_.num_agents();
    s.min_separation = start_separation_;
    s.min_clearance = start_clearance_;
    s.min_separation_between = s.min_clearance_between = std::numeric_limits<double>::infinity();
    s.time_limited_steps = time_limited_;
    std::vector<double> warm;
    for (const MpcStepRecord& k : out_.steps) {
      if (k.step > 0) warm.push_back(k.step_time_s);
      s.solved_steps += k.status == Status::Solved;
      s.fallbacks += k.fallback;
      if (k.min_clearance < s.min_clearance) s.min_clearance = k.min_clearance, s.min_separation = k.min_separation;
      if (k.between_min_clearance < s.min_clearance_between)
        s.min_clearance_between = k.between_min_clearance, s.min_separation_between = k.between_min_separation;
      s.collisions_between += k.between_min_clearance < -collision_tolerance_;
    }
    s.between_exact = std::all_of(problem_.agents.begin(), problem_.agents.end(),
                                  [](const AgentModel& a) { return double_integrator_dt(a) > 0.0; });
    s.first_step_time_s = out_.steps.empty() ? 0.0 : out_.steps.front().step_time_s;
    s.median_step_time_s = percentile(warm, 0.5);
    s.p99_step_time_s = percentile(warm, 0.99);
    s.max_step_time_s = warm.empty() ? 0.0 : *std::max_element(warm.begin(), warm.end());
    s.control_rate_hz = s.p99_step_time_s > 0.0 ? 1.0 / s.p99_step_time_s : 0.0;
    s.collisions = collisions_;
    for (int i = 0; i < problem_.num_agents(); ++i) {
      const Matrix& x = out_.executed.states[i];
      s.goals_reached += (problem_.agents[i].C * x.col(x.cols() - 1) - goals_[i]).norm() <= mpc_.goal_tolerance;
    }
    return s;
  }

  const SqpSettings& settings_;
  const MpcSettings& mpc_;
  const Problem& problem_;                // the plant's model (the planner's too, B apart)
  std::vector<Matrix> goal_refs_;         // per goal event, its reference
  Solver solver_;
  TailReplanner replanner_;               // the warm start's LQR gains (structure only)
  bool admm_loop_ = false;
  std::mt19937_64 noise_rng_;
  std::normal_distribution<double> noise_;
  double collision_tolerance_;
  std::vector<Matrix> refs_;              // the planner's references at the current step
  std::vector<Vector> goals_;             // each agent's goal position (last reference, or its event's)
  std::vector<Vector> x_;                 // the plant's states
  std::vector<Matrix> plant_B_;
  Trajectory plan_;                       // the last plan, shifted to start at the current step
  Trajectory interval_;                   // the plant's last step: 2 states and 1 input per agent
  MpcResult out_;
  double start_separation_ = 0.0, start_clearance_ = 0.0;
  int collisions_ = 0, time_limited_ = 0;
};

}  // namespace

MpcResult MpcSimulation::run(const Problem& problem, const MpcStepObserver& observer) const {
  validate(problem);
  return ClosedLoop(spec_, settings_, mpc_, problem).run(observer);
}

std::string mpc_summary_text(const MpcResult& r) {
  const MpcSummary& s = r.summary;
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(3);
  o << "closed loop:      " << s.steps << " steps, " << s.agents << " agents"
    << (s.interrupted ? " (stopped by the observer)" : "") << '\n';
  o << "solved steps:     " << s.solved_steps << " / " << s.steps << " (fallbacks " << s.fallbacks
    << ", stopped early with a checked plan " << s.time_limited_steps << ")\n";
  o << "first solve:      " << 1e3 * s.first_step_time_s << " ms (plans before the agents move)\n";
  o << "step time:        median " << 1e3 * s.median_step_time_s << " ms, p99 " << 1e3 * s.p99_step_time_s
    << " ms, max " << 1e3 * s.max_step_time_s << " ms (the steps after the first)\n";
  o.precision(1);
  o << "control rate:     " << s.control_rate_hz << " Hz (1 / p99 step time)\n";
  o.precision(4);
  o << "min separation:   " << s.min_separation << " m, clearance " << s.min_clearance
    << " m (plant, at the samples; clearance = distance - the pair's distance)\n";
  o << "collisions:       " << s.collisions << " (pair samples closer than their distance)\n";
  o << "between samples:  min separation " << s.min_separation_between << " m, clearance " << s.min_clearance_between
    << " m, " << s.collisions_between << " steps closer than the pair's distance ("
    << (s.between_exact ? "exact motion" : "straight-line estimate") << ")\n";
  o << "goals reached:    " << s.goals_reached << " / " << s.agents << '\n';
  return o.str();
}

}  // namespace turboadmm
