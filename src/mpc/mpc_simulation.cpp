#include "turboadmm/mpc/mpc_simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "turboadmm/errors.hpp"
#include "turboadmm/solver.hpp"

namespace turboadmm {

void MpcSettings::validate() const {
  if (steps < 1 || steps > 1000000) throw InvalidInputError("mpc.steps", "must be in [1, 1000000]");
  if (!(disturbance >= 0.0) || !std::isfinite(disturbance))
    throw InvalidInputError("mpc.disturbance", "must be finite and >= 0");
  if (!(goal_tolerance > 0.0) || !std::isfinite(goal_tolerance))
    throw InvalidInputError("mpc.goal_tolerance", "must be finite and > 0");
  if (!(first_solve_time_limit_s > 0.0)) throw InvalidInputError("mpc.first_solve_time_limit_s", "must be > 0 (inf: none)");
}

MpcSimulation::MpcSimulation(std::string spec, SqpSettings settings, MpcSettings mpc)
    : spec_(std::move(spec)), settings_(std::move(settings)), mpc_(mpc) {
  mpc_.validate();
  settings_.validate();
}

namespace {

// One step on: the references advanced (column t ← t + 1, the last held).
std::vector<Matrix> advanced_references(const Problem& p) {
  std::vector<Matrix> refs;
  refs.reserve(p.agents.size());
  for (const AgentModel& a : p.agents) {
    Matrix r = a.reference;
    r.leftCols(p.horizon) = a.reference.rightCols(p.horizon);
    refs.push_back(std::move(r));
  }
  return refs;
}

// The plant's pairs at its current states: the smallest distance and how many are below `limit`.
struct PlantSample {
  double closest = std::numeric_limits<double>::infinity();
  int close_pairs = 0;
};

PlantSample sample_pairs(const Problem& p, const std::vector<Vector>& x, double limit) {
  PlantSample s;
  for (const AgentPair& e : p.pairs) {
    const double d = (p.agents[e.i].C * x[e.i] - p.agents[e.j].C * x[e.j]).norm();
    s.closest = std::min(s.closest, d);
    s.close_pairs += d < limit;
  }
  return s;
}

// A plan the plant may follow: collision-free at the samples, within its boxes and dynamics, by
// the problem's own measures (a time-limited solve's best checked iterate, checked again here).
bool plan_passes_checks(const Problem& p, const SqpSettings& s, const Trajectory& plan) {
  if (plan.empty()) return false;
  double bound_scale = 1.0;
  for (const AgentModel& a : p.agents)
    for (const Vector* v : {&a.x_min, &a.x_max, &a.u_min, &a.u_max})
      for (Eigen::Index k = 0; k < v->size(); ++k)
        if (std::isfinite((*v)(k))) bound_scale = std::max(bound_scale, std::abs((*v)(k)));
  return min_separation(p, plan).distance >= p.d_safe - s.collision_tolerance &&
         bound_violation(p, plan) <= s.bound_tolerance * bound_scale && dynamics_residual(p, plan) <= 1e-6;
}

double percentile(std::vector<double> v, double q) {  // nearest rank
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t k = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<size_t>(k, 1, v.size()) - 1];
}

// The summary from the step records; `collisions`: close pair samples over the run (the records
// keep each step's closest pair only), `start_separation`: the plant's at x0.
MpcSummary summarize(const Problem& goals, const MpcResult& r, const MpcSettings& mpc, double collision_limit,
                     int collisions, double start_separation) {
  MpcSummary s;
  s.steps = static_cast<int>(r.steps.size());
  s.agents = goals.num_agents();
  s.min_separation = start_separation;
  s.min_separation_between = std::numeric_limits<double>::infinity();
  std::vector<double> times;
  for (const MpcStepRecord& k : r.steps) {
    times.push_back(k.step_time_s);
    s.solved_steps += k.status == Status::Solved;
    s.fallbacks += k.fallback;
    s.min_separation = std::min(s.min_separation, k.min_separation);
    s.min_separation_between = std::min(s.min_separation_between, k.between_min_separation);
    s.collisions_between += k.between_min_separation < collision_limit;
  }
  s.between_exact = std::all_of(goals.agents.begin(), goals.agents.end(),
                                [](const AgentModel& a) { return double_integrator_dt(a) > 0.0; });
  s.median_step_time_s = percentile(times, 0.5);
  s.p99_step_time_s = percentile(times, 0.99);
  s.max_step_time_s = times.empty() ? 0.0 : *std::max_element(times.begin(), times.end());
  s.control_rate_hz = s.p99_step_time_s > 0.0 ? 1.0 / s.p99_step_time_s : 0.0;
  s.collisions = collisions;
  for (int i = 0; i < goals.num_agents(); ++i) {
    const AgentModel& a = goals.agents[i];
    const Vector end = a.C * r.executed.states[i].col(r.executed.states[i].cols() - 1);
    s.goals_reached += (end - a.C * a.reference.col(goals.horizon)).norm() <= mpc.goal_tolerance;
  }
  return s;
}

}  // namespace

MpcResult MpcSimulation::run(const Problem& problem) const {
  validate(problem);
  using Clock = std::chrono::steady_clock;
  const int N = problem.num_agents(), K = mpc_.steps;
  Solver solver(spec_, settings_);
  solver.setup(problem);
  const bool admm_loop = solver.outer_loop() == OuterLoop::Admm;
  std::mt19937_64 rng(mpc_.seed);
  std::normal_distribution<double> noise(0.0, mpc_.disturbance);

  MpcResult out;
  out.steps.reserve(static_cast<size_t>(K));
  std::vector<Vector> x(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) {
    x[i] = problem.agents[i].x0;
    out.executed.states.push_back(Matrix(problem.agents[i].state_dim(), K + 1));
    out.executed.inputs.push_back(Matrix(problem.agents[i].input_dim(), K));
    out.executed.states[i].col(0) = x[i];
  }
  const double collision_limit = problem.d_safe - settings_.collision_tolerance;
  int collisions = 0;
  Trajectory interval;  // the plant's last step: 2 states and 1 input per agent
  interval.states.resize(static_cast<size_t>(N));
  interval.inputs.resize(static_cast<size_t>(N));
  const double start_separation = sample_pairs(problem, x, collision_limit).closest;
  Trajectory plan;  // the last plan, shifted to start at the current step
  for (int k = 0; k < K; ++k) {
    MpcStepRecord rec;
    rec.step = k;
    const auto t0 = Clock::now();
    SqpResult r;
    try {
      if (k == 0) {
        solver.set_time_limit(mpc_.first_solve_time_limit_s);
        r = solver.solve();
        solver.set_time_limit(settings_.time_limit_s);
      } else {
        ProblemParameters q;
        q.x0 = x;
        if (mpc_.shift_references) q.reference = advanced_references(solver.problem());
        solver.update(q);
        r = solver.solve(plan, admm_loop ? mpc_.duals : DualStart::Zero);
      }
    } catch (const InvalidInputError& e) {  // e.g. a disturbance pushed two agents within d_safe
      r.status = Status::InvalidInput;
      r.message = e.what();
    }
    rec.step_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
    rec.status = r.status;
    rec.outer_iterations = r.iterations;
    if (admm_loop && solver.admm_loop_info() != nullptr) rec.admm_iterations = solver.admm_loop_info()->iterations;
    // A time-limited solve's plan is followed when it passes the checks (the real-time mode).
    rec.fallback = !(r.status == Status::Solved ||
                     (r.status == Status::TimeLimit && plan_passes_checks(solver.problem(), settings_, r.trajectory)));
    if (r.status != Status::Solved) rec.message = r.message;
    if (rec.fallback) {
      if (plan.empty()) plan = reference_trajectory(solver.problem());  // nothing better: zero inputs
    } else {
      plan = r.trajectory;
      rec.plan_min_separation = r.min_separation.distance;
    }
    for (int i = 0; i < N; ++i) {  // the plant
      const AgentModel& a = problem.agents[i];
      const Vector u = plan.inputs[i].col(0);
      Vector next = a.A * x[i] + a.B * u;
      if (mpc_.disturbance > 0.0)
        for (Eigen::Index j = 0; j < next.size(); ++j) next[j] += noise(rng);
      x[i] = next;
      out.executed.inputs[i].col(k) = u;
      out.executed.states[i].col(k + 1) = x[i];
    }
    const PlantSample sample = sample_pairs(problem, x, collision_limit);
    rec.min_separation = sample.closest;
    collisions += sample.close_pairs;
    for (int i = 0; i < N; ++i) {
      interval.states[i] = out.executed.states[i].middleCols(k, 2);
      interval.inputs[i] = out.executed.inputs[i].col(k);
    }
    rec.between_min_separation = min_separation_between_samples(problem, interval).closest.distance;
    plan = shift_trajectory(solver.problem(), plan);
    out.steps.push_back(std::move(rec));
  }
  out.summary = summarize(problem, out, mpc_, collision_limit, collisions, start_separation);
  return out;
}

std::string mpc_summary_text(const MpcResult& r) {
  const MpcSummary& s = r.summary;
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(3);
  o << "closed loop:      " << s.steps << " steps, " << s.agents << " agents\n";
  o << "solved steps:     " << s.solved_steps << " / " << s.steps << " (fallbacks " << s.fallbacks << ")\n";
  o << "step time:        median " << 1e3 * s.median_step_time_s << " ms, p99 " << 1e3 * s.p99_step_time_s
    << " ms, max " << 1e3 * s.max_step_time_s << " ms\n";
  o.precision(1);
  o << "control rate:     " << s.control_rate_hz << " Hz (1 / p99 step time)\n";
  o.precision(4);
  o << "min separation:   " << s.min_separation << " m (plant, at the samples)\n";
  o << "collisions:       " << s.collisions << " (pair samples closer than d_safe)\n";
  o << "between samples:  min separation " << s.min_separation_between << " m, " << s.collisions_between
    << " steps closer than d_safe (" << (s.between_exact ? "exact motion" : "straight-line estimate") << ")\n";
  o << "goals reached:    " << s.goals_reached << " / " << s.agents << '\n';
  return o.str();
}

}  // namespace turboadmm
