#include "turboadmm/nonconvex_admm/nonconvex_admm.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "backends/admm/admm_engine.hpp"
#include "common/stopwatch.hpp"
#include "nonconvex_admm/anderson.hpp"
#include "sqp/outer_loop_common.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/scenarios/families.hpp"

namespace turboadmm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kClippedPeriodsToGrow = 2;

// Whether a residual stopped falling: the best value of each window of `periods` periods must
// beat the previous window's best by 10%.
class ProgressWindow {
 public:
  bool no_progress(double residual, int periods = 20) {
    best_ = std::min(best_, residual);
    if (++count_ < periods) return false;
    const bool stalled = best_ > 0.9 * previous_best_;
    previous_best_ = best_;
    best_ = kInf;
    count_ = 0;
    return stalled;
  }

 private:
  double best_ = kInf, previous_best_ = kInf;
  int count_ = 0;
};

// The safeguard of type-II Anderson acceleration (Zhang, O'Donoghue & Boyd 2020, simplified):
// an accelerated point is kept only while the fixed-point residual ‖T z − z‖ keeps falling;
// otherwise the loop goes back to the last plain ADMM step and forgets the history.
class SafeguardedAnderson {
 public:
  SafeguardedAnderson(Eigen::Index size, int memory)
      : memory_(memory), aa_(size, memory), z_(size), tz_(size), plain_(size) {}
  bool enabled() const { return memory_ > 0; }
  void reset() {
    aa_.reset();
    has_plain_ = false;
    previous_residual_ = kInf;
  }
  // Before an iteration: remember where it starts.
  void start(const detail::AdmmEngine& engine) {
    if (enabled()) engine.gather_state(z_);
  }
  // After the iteration's plain step: replace the engine's state by the accelerated point.
  // Returns whether the step was rejected (state set back to the last plain step).
  bool accelerate(detail::AdmmEngine& engine) {
    if (!enabled()) return false;
    engine.gather_state(tz_);
    const double residual = (tz_ - z_).norm();
    if (has_plain_ && residual > previous_residual_) {
      engine.scatter_state(plain_);
      reset();
      return true;
    }
    previous_residual_ = residual;
    plain_ = tz_;
    has_plain_ = true;
    aa_.propose(z_, tz_, tz_);
    engine.scatter_state(tz_);
    return false;
  }

 private:
  int memory_;
  detail::AndersonAccelerator aa_;
  Vector z_, tz_, plain_;
  bool has_plain_ = false;
  double previous_residual_ = kInf;
};

// Pairs and steps still short of d_safe at the agents' trajectory, worst first, in words.
std::string shortfall_report(const Problem& p, const Trajectory& traj, int max_pairs = 3) {
  struct Short {
    int pair, first, last;
    double distance;
  };
  std::vector<Short> shorts;
  for (size_t e = 0; e < p.pairs.size(); ++e) {
    const AgentPair& pair = p.pairs[e];
    Short s{static_cast<int>(e), -1, -1, kInf};
    for (int t = 1; t <= p.horizon; ++t) {
      const double d = (p.agents[pair.i].C * traj.states[pair.i].col(t) -
                        p.agents[pair.j].C * traj.states[pair.j].col(t)).norm();
      if (d >= p.d_safe) continue;
      if (s.first < 0) s.first = t;
      s.last = t;
      s.distance = std::min(s.distance, d);
    }
    if (s.first >= 0) shorts.push_back(s);
  }
  std::sort(shorts.begin(), shorts.end(), [](const Short& a, const Short& b) { return a.distance < b.distance; });
  std::ostringstream out;
  out.precision(3);
  for (size_t k = 0; k < shorts.size() && static_cast<int>(k) < max_pairs; ++k) {
    const Short& s = shorts[k];
    out << (k ? "; " : "") << "agents " << p.pairs[s.pair].i << " and " << p.pairs[s.pair].j << " at steps "
        << s.first << "-" << s.last << " come " << s.distance << " m close";
  }
  if (static_cast<int>(shorts.size()) > max_pairs) out << "; " << shorts.size() - max_pairs << " more pairs";
  out << " (d_safe " << p.d_safe << " m)";
  return out.str();
}

}  // namespace

NonconvexAdmmSolver::NonconvexAdmmSolver(AdmmSettings admm, SqpSettings settings)
    : admm_(std::move(admm)), settings_(std::move(settings)) {
  admm_.validate();
  settings_.validate();
}

NonconvexAdmmSolver::~NonconvexAdmmSolver() = default;

std::string NonconvexAdmmSolver::name() const { return to_string(admm_.variant); }

int NonconvexAdmmSolver::threads() const { return engine_ ? engine_->threads() : 0; }

void NonconvexAdmmSolver::setup(const Problem& problem) {
  const detail::Stopwatch t0;
  engine_.reset();
  settings_.validate();
  detail::check_memory(problem, settings_.memory_limit_bytes);
  validate(problem);
  warnings_ = diagnose(problem);
  problem_ = problem;
  engine_ = std::make_unique<detail::AdmmEngine>(problem_, admm_);
  info_ = AdmmInfo{};
  info_.threads = engine_->threads();
  setup_time_s_ = t0.seconds();
}

SqpResult NonconvexAdmmSolver::solve() {
  if (!engine_) return detail::invalid_result(name(), "solve() called before a successful setup()");
  return solve(reference_trajectory(problem_));
}

SqpResult NonconvexAdmmSolver::solve(const Trajectory& initial_guess) {
  const detail::Stopwatch t0;
  if (!engine_) return detail::invalid_result(name(), "solve() called before a successful setup()");
  if (const std::string e = detail::trajectory_shape_error(problem_, initial_guess); !e.empty())
    return detail::invalid_result(name(), "initial_guess: " + e);
  info_ = AdmmInfo{};
  info_.threads = engine_->threads();
  SqpResult r = run(initial_guess, /*hard=*/false, settings_.elastic_weight);
  const bool retry = settings_.admm_loop.rest_fallback && !is_solved(r.status) &&
                     r.status != Status::NumericalFailure && rest_witness_failure(problem_).empty();
  if (retry) {
    SqpResult from_rest = run(rest_trajectory(problem_), /*hard=*/true, kInf);
    from_rest.history.insert(from_rest.history.begin(), r.history.begin(), r.history.end());
    for (size_t k = 0; k < from_rest.history.size(); ++k) from_rest.history[k].iteration = static_cast<int>(k) + 1;
    from_rest.iterations = static_cast<int>(from_rest.history.size());
    from_rest.message += " (from rest with hard pair sets, after the run from the initial guess ended " +
                         std::string(to_string(r.status)) + ": " + r.message + ")";
    r = std::move(from_rest);
  }
  detail::gate_solved(problem_, settings_, r);
  detail::measure(problem_, r);
  r.warnings = warnings_;
  r.setup_time_s = setup_time_s_;
  r.solve_time_s = setup_time_s_ + t0.seconds();
  return r;
}

namespace {

// A period of the loop (K ADMM iterations, or up to the stop) as an outer-loop history entry.
struct Period {
  int start_iteration = 1;
  long inner_iterations = 0;
  int fallbacks = 0;
  double start_time = 0.0;
};

}  // namespace

SqpResult NonconvexAdmmSolver::run(const Trajectory& start, bool hard, double elastic_weight) {
  detail::AdmmEngine& w = *engine_;
  const AdmmLoopSettings& loop = settings_.admm_loop;
  const detail::Stopwatch t0;
  SqpResult r;
  r.backend = name();

  Linearization lin = linearize_pairs(problem_, start, settings_.first_linearization(problem_));
  lin.elastic_weight = hard ? kInf : elastic_weight;
  w.reset_consensus(lin, start);
  SafeguardedAnderson anderson(w.state_size(), loop.anderson_memory);

  const int N = w.num_agents(), E = w.num_pairs();
  const int first_iteration = info_.iterations;  // iterations of earlier runs of this solve

  Period period;
  double f_prev = kInf;
  int tie_breaks = lin.tie_breaks;
  double linearized_at = min_separation(problem_, start).distance;
  Trajectory agents;
  // Closes the current period into a history entry (objective and checks at the agents' trajectory).
  auto close_period = [&](int k, const detail::AdmmConvergence& conv, Status qp_status) {
    SqpIterationInfo it;
    it.iteration = static_cast<int>(r.history.size()) + 1;
    agents = w.agent_trajectory();
    it.objective = objective(problem_, agents);
    it.objective_change = detail::relative_change(it.objective, f_prev);
    f_prev = it.objective;
    it.min_separation = min_separation(problem_, agents).distance;
    it.max_violation = std::max({0.0, problem_.d_safe - it.min_separation, bound_violation(problem_, agents),
                                 dynamics_residual(problem_, agents)});
    it.tie_breaks = tie_breaks;
    it.linearization_separation = linearized_at;
    it.elastic_weight = lin.elastic_weight;
    it.qp.status = qp_status;
    it.qp.iterations = k - period.start_iteration + 1;
    it.qp.inner_iterations = period.inner_iterations;
    it.qp.hotstart_fallbacks = period.fallbacks;
    it.qp.primal_residual = conv.primal;
    it.qp.dual_residual = conv.dual;
    it.qp.objective = it.objective;
    it.qp_wall_time_s = t0.seconds() - period.start_time;
    r.history.push_back(it);
    period = Period{k + 1, 0, 0, t0.seconds()};
  };

  bool stop = false;
  int clipped_periods = 0;
  ProgressWindow stuck;
  bool period_clipped = false;
  detail::AdmmConvergence conv;
#pragma omp parallel num_threads(w.threads()) if (w.threads() > 1)
  for (int k = 1; !stop; ++k) {
#pragma omp single
    anderson.start(w);
#pragma omp for schedule(static)
    for (int i = 0; i < N; ++i) w.update_agent(i, k == 1);
#pragma omp for schedule(static)
    for (int e = 0; e < E; ++e) w.update_pair(e, lin);
#pragma omp single
    {
      info_.iterations = first_iteration + k;
      const detail::AgentTally tally = w.tally_agents();
      info_.qp_iterations += tally.qp_iterations;
      info_.hotstart_fallbacks += tally.hotstart_fallbacks;
      info_.riccati_solutions += tally.riccati_solutions;
      info_.working_set_solutions += tally.working_set_solutions;
      period.inner_iterations += tally.qp_iterations;
      period.fallbacks += tally.hotstart_fallbacks;
      conv = w.reduce_residuals();
      period_clipped = period_clipped || conv.shortfall > 0.0;
      if (admm_.record_history) info_.history.push_back({conv.primal, conv.dual, tally.qp_iterations});
      if (tally.failed_agent >= 0) {
        r.status = w.agents_outcome_status(tally.failed_agent);
        r.message = w.agent_failure_message(tally.failed_agent, k);
        close_period(k, conv, r.status);
        stop = true;
      } else if (conv.converged() && w.stationarity_drift(lin) <= loop.stationarity_tolerance) {
        // A KKT point of the elastic problem: of the nonconvex one if no slack is left.
        const Trajectory candidate = w.agent_trajectory();
        const bool slack_left = conv.shortfall > 0.0;
        if (!slack_left && detail::solution_check_failure(problem_, settings_, candidate).empty()) {
          r.status = Status::Solved;
          r.message = "converged: ADMM residuals within tolerance, normals consistent with the consensus, "
                      "collision-free";
          close_period(k, conv, Status::Solved);
          stop = true;
        } else if (slack_left && lin.elastic_weight < settings_.elastic_weight_max) {
          close_period(k, conv, Status::Solved);
          lin.elastic_weight = std::min(lin.elastic_weight * settings_.elastic_growth, settings_.elastic_weight_max);
          anderson.reset();
        } else if (slack_left) {
          r.status = Status::LocallyInfeasible;
          r.message = "converged with collision shortfall at the largest elastic weight (" +
                      std::to_string(lin.elastic_weight) + "): " + shortfall_report(problem_, candidate);
          close_period(k, conv, Status::Solved);
          stop = true;
        }
      }
      if (!stop && k >= loop.max_iterations) {
        r.status = Status::MaxIterations;
        r.message = "ADMM iteration limit (" + std::to_string(loop.max_iterations) + ") reached";
        close_period(k, conv, Status::MaxIterations);
        stop = true;
      } else if (!stop && t0.seconds() > admm_.time_limit_s) {
        r.status = Status::TimeLimit;
        r.message = "ADMM time limit reached";
        close_period(k, conv, Status::TimeLimit);
        stop = true;
      }
      if (!stop && k % loop.relinearize_every == 0) {
        close_period(k, conv, conv.converged() ? Status::Solved : Status::Unsolved);
        // A clipped pair step moves copies by μ/ρ (20 m at the defaults): clipping in period
        // after period is the signature of a convexification with no collision-free point
        // nearby, where ADMM converges slowly if at all. Raise μ without waiting for convergence.
        // At the cap, a trajectory that keeps colliding while the primal residual stops falling
        // is locally infeasible (ADMM on an infeasible QP: the residual tends to a constant).
        clipped_periods = period_clipped ? clipped_periods + 1 : 0;
        period_clipped = false;
        const bool at_cap = lin.elastic_weight >= settings_.elastic_weight_max;
        if (clipped_periods >= kClippedPeriodsToGrow && !at_cap) {
          lin.elastic_weight = std::min(lin.elastic_weight * settings_.elastic_growth, settings_.elastic_weight_max);
          clipped_periods = 0;
        }
        const bool colliding = r.history.back().min_separation < problem_.d_safe - settings_.collision_tolerance;
        if (at_cap && lin.is_elastic() && colliding && stuck.no_progress(conv.primal)) {
          r.status = Status::LocallyInfeasible;
          r.message = "the trajectory keeps colliding at the largest elastic weight (" +
                      std::to_string(lin.elastic_weight) + "): " + shortfall_report(problem_, w.agent_trajectory());
          stop = true;
        }
      }
      if (!stop && k % loop.relinearize_every == 0) {
        // New normals from the plain (projected) step's consensus: with hard pair sets it lies in
        // every half-space, so each new half-space contains it. Normals already consistent where
        // multipliers act: keep the QP and Anderson's history (the tail is one convex QP).
        if (w.stationarity_drift(lin) > loop.stationarity_tolerance) {
          tie_breaks = w.relinearize(lin);
          linearized_at = w.consensus_separation();
          anderson.reset();
        } else {
          anderson.accelerate(w);
        }
      } else if (!stop) {
        anderson.accelerate(w);
      }
    }  // implicit barrier: every thread sees `stop`
  }

  info_.primal_residual = conv.primal;
  info_.dual_residual = conv.dual;
  info_.primal_tolerance = conv.primal_tol;
  info_.dual_tolerance = conv.dual_tol;
  info_.max_shortfall = conv.shortfall;
  info_.status = r.status;
  info_.message = r.message;
  info_.total_time_s += t0.seconds();
  r.iterations = static_cast<int>(r.history.size());
  r.trajectory = w.agent_trajectory();
  multipliers_ = w.pair_multipliers(lin);
  r.qp_time_s = t0.seconds();
  return r;
}

}  // namespace turboadmm
