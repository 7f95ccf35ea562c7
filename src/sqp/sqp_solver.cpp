#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/stopwatch.hpp"
#include "sqp/solution_check.hpp"
#include "turboadmm/backends/registry.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/sqp/sqp.hpp"

namespace turboadmm {

namespace {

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

// The pairs that stay closer than d_safe − tolerance, worst first (at most `max_pairs`),
// each with the first and last offending step and its closest distance, in words.
std::string colliding_pairs_message(const Problem& p, const Trajectory& traj, double tolerance, int max_pairs) {
  struct Offender {
    int i, j, first, last;
    double closest;
  };
  std::vector<Offender> offenders;
  for (const auto& pair : p.pairs) {
    Offender o{pair.i, pair.j, -1, -1, std::numeric_limits<double>::infinity()};
    for (int t = 0; t <= p.horizon; ++t) {
      const double d = (p.agents[pair.i].C * traj.states[pair.i].col(t) - p.agents[pair.j].C * traj.states[pair.j].col(t)).norm();
      if (d >= p.d_safe - tolerance) continue;
      if (o.first < 0) o.first = t;
      o.last = t;
      o.closest = std::min(o.closest, d);
    }
    if (o.first >= 0) offenders.push_back(o);
  }
  std::sort(offenders.begin(), offenders.end(),
            [](const Offender& a, const Offender& b) { return a.closest < b.closest; });
  std::ostringstream s;
  s.precision(3);
  for (std::size_t k = 0; k < offenders.size() && static_cast<int>(k) < max_pairs; ++k) {
    const Offender& o = offenders[k];
    s << (k ? "; " : "") << "agents " << o.i << " and " << o.j << " at steps " << o.first;
    if (o.last != o.first) s << "-" << o.last;
    s << " stay " << o.closest << " m apart";
  }
  if (static_cast<int>(offenders.size()) > max_pairs) s << "; " << offenders.size() - max_pairs << " more pairs";
  s << " (d_safe " << p.d_safe << ")";
  return s.str();
}

}  // namespace

void SqpSettings::validate() const {
  if (max_iterations < 1) throw InvalidInputError("sqp.max_iterations", "must be >= 1");
  if (!(objective_tolerance > 0.0)) throw InvalidInputError("sqp.objective_tolerance", "must be > 0");
  if (!(collision_tolerance >= 0.0)) throw InvalidInputError("sqp.collision_tolerance", "must be >= 0");
  if (!(linearization.tie_break_distance >= 0.0))
    throw InvalidInputError("sqp.linearization.tie_break_distance", "must be >= 0");
  if (!(reference_tie_break >= 0.0)) throw InvalidInputError("sqp.reference_tie_break", "must be >= 0");
  if (!(bound_tolerance > 0.0) || !std::isfinite(bound_tolerance))
    throw InvalidInputError("sqp.bound_tolerance", "must be finite and > 0");
  if (!(dynamics_tolerance > 0.0) || !std::isfinite(dynamics_tolerance))
    throw InvalidInputError("sqp.dynamics_tolerance", "must be finite and > 0");
  if (!(elastic_weight > 0.0)) throw InvalidInputError("sqp.elastic_weight", "must be > 0 (inf: hard pair rows)");
  if (!(elastic_weight_max >= elastic_weight))
    throw InvalidInputError("sqp.elastic_weight_max", "must be >= elastic_weight");
  if (!(elastic_growth > 1.0) || !std::isfinite(elastic_growth))
    throw InvalidInputError("sqp.elastic_growth", "must be finite and > 1");
  if (!(memory_limit_bytes >= 0.0)) throw InvalidInputError("sqp.memory_limit_bytes", "must be >= 0 (0: no limit)");
}

namespace {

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
  const std::string failure = detail::failed_solution_check(
      problem, r.trajectory,
      {settings.collision_tolerance, settings.bound_tolerance, settings.dynamics_tolerance});
  if (failure.empty()) return;
  r.status = Status::Inaccurate;
  r.message = "converged, but the trajectory fails the problem's checks: " + failure;
}

}  // namespace

LinearizationOptions SqpSettings::first_linearization(const Problem& problem) const {
  LinearizationOptions options = linearization;
  // Only pairs that collide at the starting point: a collision-free guess (e.g. the previous
  // MPC solution) keeps its own normals.
  options.tie_break_distance =
      std::max(options.tie_break_distance, reference_tie_break * (problem.d_safe - collision_tolerance));
  return options;
}

SqpTotals iteration_totals(const SqpResult& result) {
  SqpTotals t;
  for (const SqpIterationInfo& it : result.history) {
    t.qp_iterations += it.qp.iterations;
    t.inner_iterations += it.qp.inner_iterations;
    t.hotstart_fallbacks += it.qp.hotstart_fallbacks;
    t.qp_wall_time_s += it.qp_wall_time_s;
  }
  return t;
}

SqpSolver::SqpSolver(std::unique_ptr<QpBackend> backend, SqpSettings settings)
    : backend_(std::move(backend)), settings_(std::move(settings)) {
  if (!backend_) throw InvalidInputError("backend", "no QP backend given");
}

void SqpSolver::setup(const Problem& problem) {
  const detail::Stopwatch t0;
  is_setup_ = false;
  settings_.validate();
  check_memory(problem, settings_.memory_limit_bytes);  // from sizes alone, before any copy
  validate(problem);
  warnings_ = diagnose(problem);
  problem_ = problem;
  backend_->setup(problem_);
  is_setup_ = true;
  setup_time_s_ = t0.seconds();
}

SqpResult SqpSolver::solve() {
  return solve(reference_trajectory(problem_));  // solve(guess) rejects a solver that is not set up
}

SqpResult SqpSolver::solve(const Trajectory& initial_guess) {
  const detail::Stopwatch t0;
  if (!is_setup_) return invalid_result(backend_->name(), "solve() called before a successful setup()");
  if (const std::string shape_error = trajectory_shape_error(problem_, initial_guess); !shape_error.empty())
    return invalid_result(backend_->name(), "initial_guess: " + shape_error);
  SqpResult r;
  r.backend = backend_->name();
  Trajectory point = initial_guess;
  double f_prev = std::numeric_limits<double>::infinity();
  double elastic_weight = settings_.elastic_weight;  // μ, raised while converged but colliding
  for (int k = 1; k <= settings_.max_iterations; ++k) {
    Linearization lin = linearize_pairs(
        problem_, point, k == 1 ? settings_.first_linearization(problem_) : settings_.linearization);
    lin.elastic_weight = elastic_weight;
    const detail::Stopwatch t_qp;
    QpSolveResult qp = backend_->solve(lin, point);
    SqpIterationInfo it;
    it.iteration = k;
    it.qp_wall_time_s = t_qp.seconds();
    it.tie_breaks = lin.tie_breaks;
    it.elastic_weight = elastic_weight;
    it.qp = qp.info;
    r.qp_time_s += it.qp_wall_time_s;
    r.iterations = k;
    if (!is_solved(qp.info.status)) {
      r.status = qp.info.status;  // the message says it was the QP, not the SQP loop
      r.message = qp_failure_message(k, qp.info, r.backend);
      r.trajectory = std::move(qp.trajectory);
      r.history.push_back(it);
      break;
    }
    it.objective = objective(problem_, qp.trajectory);
    it.objective_change = relative_change(it.objective, f_prev);
    it.min_separation = min_separation(problem_, qp.trajectory).distance;
    it.max_violation = std::max({0.0, problem_.d_safe - it.min_separation, bound_violation(problem_, qp.trajectory),
                                 dynamics_residual(problem_, qp.trajectory)});
    r.history.push_back(it);
    r.trajectory = std::move(qp.trajectory);
    const bool collision_free = it.min_separation >= problem_.d_safe - settings_.collision_tolerance;
    const bool converged = it.objective_change < settings_.objective_tolerance;  // true objective, no penalty
    if (converged && collision_free) {
      r.status = Status::Solved;
      r.message = "converged: relative objective change " + std::to_string(it.objective_change) +
                  " and collision-free";
      break;
    }
    // Converged with slacks left: the penalty is too cheap, or no collision-free point is
    // near. Raise μ; at the cap, say which pairs stay too close.
    if (converged && lin.is_elastic()) {
      if (elastic_weight >= settings_.elastic_weight_max) {
        r.status = Status::LocallyInfeasible;
        std::ostringstream m;
        m << "converged at the largest elastic weight " << elastic_weight << " but not collision-free: "
          << colliding_pairs_message(problem_, r.trajectory, settings_.collision_tolerance, 3);
        r.message = m.str();
        break;
      }
      elastic_weight = std::min(elastic_weight * settings_.elastic_growth, settings_.elastic_weight_max);
    }
    f_prev = it.objective;
    point = r.trajectory;
  }
  if (r.status == Status::Unsolved) {
    r.status = Status::MaxIterations;
    r.message = "SQP iteration limit (" + std::to_string(settings_.max_iterations) + ") reached";
  }
  gate_solved(problem_, settings_, r);
  measure(problem_, r);
  r.warnings = warnings_;
  r.setup_time_s = setup_time_s_;
  r.solve_time_s = setup_time_s_ + t0.seconds();
  return r;
}

SqpResult solve(const Problem& problem, const std::string& spec, const SqpSettings& settings) {
  const detail::Stopwatch t0;
  try {
    SqpSolver solver(make_backend(spec), settings);
    solver.setup(problem);
    SqpResult r = solver.solve();
    r.solve_time_s = t0.seconds();
    return r;
  } catch (const InvalidInputError& e) {
    return invalid_result(spec, e.what());
  }
}

}  // namespace turboadmm
