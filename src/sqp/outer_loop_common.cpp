#include "sqp/outer_loop_common.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "sqp/solution_check.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm::detail {

double relative_change(double f, double f_prev) {
  if (!std::isfinite(f_prev)) return std::numeric_limits<double>::infinity();  // first iteration
  return std::abs(f - f_prev) / std::max(std::abs(f_prev), std::numeric_limits<double>::min());
}

// Quality measures of the returned trajectory, computed from the problem, not the solver.
void measure(const Problem& problem, SqpResult& r) {
  if (r.trajectory.empty()) return;
  r.objective = objective(problem, r.trajectory);
  r.min_separation = min_separation(problem, r.trajectory);
  r.mean_terminal_error = mean_terminal_error(problem, r.trajectory);
  r.dynamics_residual = dynamics_residual(problem, r.trajectory);
  r.bound_violation = bound_violation(problem, r.trajectory);
}

void measure_iterate(const Problem& problem, const Trajectory& trajectory, double f_prev, SqpIterationInfo& it,
                     LoopRunner& runner) {
  it.objective = objective(problem, trajectory);
  it.objective_change = relative_change(it.objective, f_prev);
  const Separation closest = min_separation(problem, trajectory, runner);
  it.min_separation = closest.distance;
  it.min_clearance = closest.clearance();
  it.min_obstacle_clearance = min_obstacle_clearance(problem, trajectory).clearance;
  it.max_violation = std::max({0.0, -it.min_clearance, -it.min_obstacle_clearance, bound_violation(problem, trajectory),
                               dynamics_residual(problem, trajectory)});
}

std::string qp_failure_message(int iteration, const QpSolveInfo& qp, const std::string& backend) {
  std::ostringstream s;
  s << "QP of SQP iteration " << iteration << " not solved by " << backend << ": " << to_string(qp.status)
    << " (" << qp.solver_status << ")";
  return s.str();
}

SqpResult invalid_result(const std::string& backend, const std::string& message) {
  SqpResult r;
  r.backend = backend;
  r.status = Status::InvalidInput;
  r.message = message;
  return r;
}

// Empty when the trajectory has the problem's agents and shapes.
std::string trajectory_shape_error(const Problem& p, const Trajectory& traj) {
  if (traj.states.size() != p.agents.size() || traj.inputs.size() != p.agents.size())
    return "expected " + std::to_string(p.num_agents()) + " agents";
  for (int i = 0; i < p.num_agents(); ++i) {
    const auto& a = p.agents[i];
    if (traj.states[i].rows() != a.state_dim() || traj.states[i].cols() != p.horizon + 1 ||
        traj.inputs[i].rows() != a.input_dim() || traj.inputs[i].cols() != p.horizon)
      return "agent " + std::to_string(i) + " has the wrong state or input shape";
    if (!traj.states[i].allFinite() || !traj.inputs[i].allFinite())
      return "agent " + std::to_string(i) + " has NaN or Inf entries";
  }
  return "";
}

void check_memory(const Problem& problem, double limit_bytes) {
  const double estimate = detail::estimated_solve_bytes(problem);
  if (limit_bytes > 0.0 && estimate > limit_bytes) {
    std::ostringstream s;
    s.precision(3);
    s << problem.num_agents() << " agents, " << problem.pairs.size() << " pairs, horizon " << problem.horizon
      << ": the solve would need about " << estimate / (1 << 30) << " GiB, above the limit of "
      << limit_bytes / (1 << 30) << " GiB (SqpSettings::memory_limit_bytes)";
    throw InvalidInputError("problem", s.str());
  }
}

// A converged loop earns Solved only if the trajectory passes the problem's own checks.
void gate_solved(const Problem& problem, const SqpSettings& settings, SqpResult& r) {
  if (r.status != Status::Solved) return;
  const std::string failure = solution_check_failure(problem, settings, r.trajectory);
  if (failure.empty()) return;
  r.status = Status::Inaccurate;
  r.message = "converged, but the trajectory fails the problem's checks: " + failure;
}

std::string solution_check_failure(const Problem& problem, const SqpSettings& settings, const Trajectory& trajectory) {
  return failed_solution_check(problem, trajectory,
                               {settings.collision_tolerance, settings.bound_tolerance, settings.dynamics_tolerance,
                                settings.between_samples});
}

void BestCheckedIterate::offer(const Problem& problem, const SqpSettings& settings, const Trajectory& trajectory,
                               const SqpIterationInfo& it) {
  if (!active_ || (found_ && !(it.objective < info_.objective))) return;
  if (!(it.min_clearance >= -settings.collision_tolerance)) return;  // cheap first
  if (!solution_check_failure(problem, settings, trajectory).empty()) return;
  found_ = true;
  trajectory_ = trajectory;
  info_ = it;
}

void BestCheckedIterate::finish_time_limit(double limit, const std::string& what, SqpResult& r) const {
  std::ostringstream s;
  s.precision(6);
  s << "time limit (" << limit << " s) reached after " << what;
  finish_early(Status::TimeLimit, s.str(), r);
}

void BestCheckedIterate::finish_interrupted(const std::string& what, SqpResult& r) const {
  finish_early(Status::Interrupted, "stopped by the observer after " + what, r);
}

void BestCheckedIterate::finish_early(Status status, const std::string& reason, SqpResult& r) const {
  std::ostringstream s;
  s.precision(6);
  s << reason;
  if (found_) {
    s << ": the best iterate that passes the problem's checks is returned (outer iteration " << info_.iteration
      << ", objective " << info_.objective << ", min separation " << info_.min_separation
      << "; not a converged point: its QP's residuals were primal " << info_.qp.primal_residual << ", dual "
      << info_.qp.dual_residual << ")";
    r.trajectory = trajectory_;
  } else {
    s << "; no iterate passed the problem's checks yet: the last one is returned, not collision-free or "
         "within its boxes";
  }
  r.status = status;
  r.message = s.str();
}

SolveProgress outer_iteration_progress(OuterLoop loop, const SqpIterationInfo& it, double elapsed_s,
                                       long admm_iterations, const AdmmInfo* admm) {
  SolveProgress p;
  p.event = ProgressEvent::OuterIteration;
  p.loop = loop;
  p.outer_iteration = it.iteration;
  p.admm_iterations = admm_iterations;
  p.elapsed_s = elapsed_s;
  p.objective = it.objective;
  p.objective_change = it.objective_change;
  p.min_separation = it.min_separation;
  p.min_clearance = it.min_clearance;
  p.max_violation = it.max_violation;
  p.primal_residual = it.qp.primal_residual;
  p.dual_residual = it.qp.dual_residual;
  p.elastic_weight = it.elastic_weight;
  p.iteration = &it;
  p.admm = admm;
  return p;
}

bool observer_stops(const SolveObserver& observer, const SolveProgress& progress, std::exception_ptr& error) {
  if (!observer || error) return static_cast<bool>(error);
  try {
    return observer(progress) == ObserverAction::Stop;
  } catch (...) {
    error = std::current_exception();
    return true;
  }
}

std::string colliding_pairs_message(const Problem& p, const Trajectory& traj, double tolerance, int max_pairs) {
  struct Offender {
    int i, j, first, last;
    double closest, required;
  };
  std::vector<Offender> offenders;
  for (const auto& pair : p.pairs) {
    Offender o{pair.i, pair.j, -1, -1, std::numeric_limits<double>::infinity(), p.pair_distance(pair)};
    for (int t = 0; t <= p.horizon; ++t) {
      const double d = (p.agents[pair.i].C * traj.states[pair.i].col(t) - p.agents[pair.j].C * traj.states[pair.j].col(t)).norm();
      if (d >= p.pair_distance(pair) - tolerance) continue;
      if (o.first < 0) o.first = t;
      o.last = t;
      o.closest = std::min(o.closest, d);
    }
    if (o.first >= 0) offenders.push_back(o);
  }
  std::sort(offenders.begin(), offenders.end(),
            [](const Offender& a, const Offender& b) { return a.closest - a.required < b.closest - b.required; });
  const bool uniform = !p.has_radii();
  std::ostringstream s;
  s.precision(3);
  for (std::size_t k = 0; k < offenders.size() && static_cast<int>(k) < max_pairs; ++k) {
    const Offender& o = offenders[k];
    s << (k ? "; " : "") << "agents " << o.i << " and " << o.j << " at steps " << o.first;
    if (o.last != o.first) s << "-" << o.last;
    s << " stay " << o.closest << " m apart";
    if (o.required - o.closest < 1e-3) s << " (short by " << o.required - o.closest << " m)";  // "2 m" would hide it
    if (!uniform) s << " (pair distance " << o.required << ")";
  }
  if (static_cast<int>(offenders.size()) > max_pairs) s << "; " << offenders.size() - max_pairs << " more pairs";
  if (uniform) s << " (d_safe " << p.d_safe << ")";
  return s.str();
}


}  // namespace turboadmm::detail
