#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/stopwatch.hpp"
#include "sqp/outer_loop_common.hpp"
#include "sqp/solution_check.hpp"
#include "turboadmm/backends/registry.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/solver.hpp"
#include "turboadmm/sqp/sqp.hpp"

namespace turboadmm {

using detail::check_memory;
using detail::colliding_pairs_message;
using detail::gate_solved;
using detail::invalid_result;
using detail::measure;
using detail::qp_failure_message;
using detail::trajectory_shape_error;

const char* to_string(OuterLoop loop) {
  switch (loop) {
    case OuterLoop::Auto: return "auto";
    case OuterLoop::Sqp: return "sqp";
    case OuterLoop::Admm: return "admm";
  }
  return "unknown";
}

OuterLoop outer_loop_from_string(const std::string& name) {
  for (OuterLoop loop : {OuterLoop::Auto, OuterLoop::Sqp, OuterLoop::Admm})
    if (name == to_string(loop)) return loop;
  throw InvalidInputError("sqp.outer", "unknown outer loop '" + name + "' (expected auto, sqp or admm)");
}

void AdmmLoopSettings::validate() const {
  if (relinearize_every < 1) throw InvalidInputError("sqp.admm_loop.relinearize_every", "must be >= 1");
  if (anderson_memory < 0 || anderson_memory > 50)
    throw InvalidInputError("sqp.admm_loop.anderson_memory", "must be in 0..50");
  if (max_iterations < 1) throw InvalidInputError("sqp.admm_loop.max_iterations", "must be >= 1");
  if (!(stationarity_tolerance > 0.0) || !std::isfinite(stationarity_tolerance))
    throw InvalidInputError("sqp.admm_loop.stationarity_tolerance", "must be finite and > 0");
  if (!(stationarity_tolerance_rel >= 0.0) || !std::isfinite(stationarity_tolerance_rel))
    throw InvalidInputError("sqp.admm_loop.stationarity_tolerance_rel", "must be finite and >= 0");
  if (!(pair_join_distance > 0.0) || !std::isfinite(pair_join_distance))
    throw InvalidInputError("sqp.admm_loop.pair_join_distance", "must be finite and > 0 (units of d_safe)");
  if (!(pair_leave_distance >= pair_join_distance))
    throw InvalidInputError("sqp.admm_loop.pair_leave_distance",
                            "must be >= pair_join_distance (units of d_safe; inf: every copy always)");
  if (!(polish_residual >= 1.0) || !std::isfinite(polish_residual))
    throw InvalidInputError("sqp.admm_loop.polish_residual", "must be finite and >= 1 (times the ADMM tolerances)");
  if (polish_rounds < 1) throw InvalidInputError("sqp.admm_loop.polish_rounds", "must be >= 1");
}

double SqpSettings::grown_elastic_weight(double weight) const {
  return std::min(weight * elastic_growth, elastic_weight_max);
}

void SqpSettings::validate() const {
  if (outer != OuterLoop::Auto && outer != OuterLoop::Sqp && outer != OuterLoop::Admm)
    throw InvalidInputError("sqp.outer", "not an OuterLoop value");
  admm_loop.validate();
  if (max_iterations < 1) throw InvalidInputError("sqp.max_iterations", "must be >= 1");
  if (!(time_limit_s > 0.0)) throw InvalidInputError("sqp.time_limit_s", "must be > 0 (inf: none)");
  if (observe_every < 0) throw InvalidInputError("sqp.observe_every", "must be >= 0 (0: outer iterations only)");
  if (!(objective_tolerance > 0.0)) throw InvalidInputError("sqp.objective_tolerance", "must be > 0");
  if (!(collision_tolerance >= 0.0)) throw InvalidInputError("sqp.collision_tolerance", "must be >= 0");
  if (!(linearization.tie_break_distance >= 0.0))
    throw InvalidInputError("sqp.linearization.tie_break_distance", "must be >= 0");
  if (!(linearization.tie_break_fraction >= 0.0) || !std::isfinite(linearization.tie_break_fraction))
    throw InvalidInputError("sqp.linearization.tie_break_fraction", "must be finite and >= 0");
  if (!std::isfinite(linearization.tie_break_tolerance))
    throw InvalidInputError("sqp.linearization.tie_break_tolerance", "must be finite");
  if (!(reference_tie_break >= 0.0)) throw InvalidInputError("sqp.reference_tie_break", "must be >= 0");
  if (!(bound_tolerance > 0.0) || !std::isfinite(bound_tolerance))
    throw InvalidInputError("sqp.bound_tolerance", "must be finite and > 0");
  if (!(dynamics_tolerance > 0.0) || !std::isfinite(dynamics_tolerance))
    throw InvalidInputError("sqp.dynamics_tolerance", "must be finite and > 0");
  if (!(elastic_weight > 0.0)) throw InvalidInputError("sqp.elastic_weight", "must be > 0 (inf: hard pair rows)");
  // Hard rows (inf) never escalate: elastic_weight_max is then not read.
  if (std::isfinite(elastic_weight) && !(elastic_weight_max >= elastic_weight))
    throw InvalidInputError("sqp.elastic_weight_max", "must be >= elastic_weight");
  if (!(elastic_growth > 1.0) || !std::isfinite(elastic_growth))
    throw InvalidInputError("sqp.elastic_growth", "must be finite and > 1");
  if (!(memory_limit_bytes >= 0.0)) throw InvalidInputError("sqp.memory_limit_bytes", "must be >= 0 (0: no limit)");
}


LinearizationOptions SqpSettings::first_linearization(const Problem& problem) const {
  LinearizationOptions options = linearization;
  // Only pairs that collide at the starting point: a collision-free guess (e.g. the previous
  // MPC solution) keeps its own normals.
  (void)problem;
  options.tie_break_fraction = std::max(options.tie_break_fraction, reference_tie_break);
  options.tie_break_tolerance = collision_tolerance;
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
  if (settings_.between_samples)
    throw InvalidInputError("sqp.between_samples", "the SQP loop has no sub-sample rows yet: use the ADMM outer "
                                                   "loop (turbo, hotstart, base with outer = admm)");
  check_memory(problem, settings_.memory_limit_bytes);  // from sizes alone, before any copy
  validate(problem);
  warnings_ = diagnose(problem);
  problem_ = problem;
  backend_->setup(problem_);
  is_setup_ = true;
  setup_time_s_ = t0.seconds();
}

SqpSettings SqpSettings::with_time_limit(double seconds) const {
  SqpSettings s = *this;
  s.time_limit_s = seconds;
  s.validate();
  return s;
}

void SqpSolver::set_time_limit(double seconds) { settings_ = settings_.with_time_limit(seconds); }
void SqpSolver::update_settings(const SqpSettings& settings) {
  settings.validate();
  settings_ = settings;
}

void SqpSolver::update(const ProblemParameters& parameters) {
  const detail::Stopwatch t0;
  if (!is_setup_) throw InvalidInputError("update", "called before a successful setup()");
  // Checked first (throws with problem_ unchanged); a start a solved plan can reach is accepted.
  apply_parameters(problem_, parameters, settings_.collision_tolerance);
  // warnings_ stay: diagnose() looks at the structure only (A, B, C, Q, R, Q_T), not x0 or r.
  backend_->update(problem_);
  setup_time_s_ = t0.seconds();  // what this step's solve paid before its iterations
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
  detail::BestCheckedIterate best(settings_.time_limit_s, static_cast<bool>(observer_));
  std::exception_ptr observer_error;
  bool stop_requested = false;
  long admm_iterations = 0;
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
    it.linearization_clearance =
        std::min(min_separation(problem_, point).clearance(), min_obstacle_clearance(problem_, point).clearance);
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
    detail::measure_iterate(problem_, qp.trajectory, f_prev, it);
    best.offer(problem_, settings_, qp.trajectory, it);
    r.history.push_back(it);
    r.trajectory = std::move(qp.trajectory);
    const AdmmInfo* admm = backend_->admm_info();
    if (admm) admm_iterations += qp.info.iterations;
    // Asked to stop, the loop still ends solved when this iteration converged (tested below).
    stop_requested = detail::observer_stops(
        observer_, detail::outer_iteration_progress(OuterLoop::Sqp, r.history.back(), t0.seconds(), admm_iterations, admm),
        observer_error);
    const bool pairs_apart = it.min_clearance >= -settings_.collision_tolerance;
    // Obstacle rows are hard and conservative, so a shortfall here is the QP's accuracy: the loop
    // goes on (a new linearization at the slightly-inside point), and no μ can help.
    const bool obstacles_clear = it.min_obstacle_clearance >= -settings_.collision_tolerance;
    const bool converged = it.objective_change < settings_.objective_tolerance;  // true objective, no penalty
    if (converged && pairs_apart && obstacles_clear) {
      r.status = Status::Solved;
      r.message = "converged: relative objective change " + std::to_string(it.objective_change) +
                  " and collision-free";
      break;
    }
    // Converged but colliding: the penalty is too cheap, or no collision-free point is near.
    // Raise μ; at the cap, say which pairs stay too close. A shortfall within the box
    // tolerance is the QP's accuracy (OSQP's polish failed, ~1e-5 m), not slack: at the cap
    // the loop then goes on as with hard rows. (Raising μ on such shortfalls still helps:
    // OSQP solved crossing-20 seeds 0-2 that way, and ends max_iterations on them without.)
    if (converged && lin.is_elastic() && !pairs_apart) {
      const double shortfall = -it.min_clearance;
      const bool slack_left = shortfall > settings_.bound_tolerance * std::max(1.0, problem_.max_pair_distance());
      if (elastic_weight < settings_.elastic_weight_max) {
        elastic_weight = settings_.grown_elastic_weight(elastic_weight);
      } else if (slack_left) {
        r.status = Status::LocallyInfeasible;
        std::ostringstream m;
        m << "converged at the largest elastic weight " << elastic_weight << " but not collision-free: "
          << colliding_pairs_message(problem_, r.trajectory, settings_.collision_tolerance, 3);
        r.message = m.str();
        break;
      }
    }
    f_prev = it.objective;
    point = r.trajectory;
    if (stop_requested) {
      best.finish_interrupted(std::to_string(k) + " SQP iterations", r);
      break;
    }
    if (t0.seconds() > settings_.time_limit_s) {
      best.finish_time_limit(settings_.time_limit_s, std::to_string(k) + " SQP iterations", r);
      break;
    }
  }
  if (observer_error) std::rethrow_exception(observer_error);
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
    Solver solver(spec, settings);
    solver.setup(problem);
    SqpResult r = solver.solve();
    r.solve_time_s = t0.seconds();
    return r;
  } catch (const InvalidInputError& e) {
    return invalid_result(spec, e.what());
  }
}

}  // namespace turboadmm
