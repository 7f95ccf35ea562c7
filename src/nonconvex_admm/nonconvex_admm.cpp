#include "turboadmm/nonconvex_admm/nonconvex_admm.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <utility>

#include "backends/admm/admm_engine.hpp"
#include "common/iteration_team.hpp"
#include "common/stopwatch.hpp"
#include "nonconvex_admm/anderson.hpp"
#include "nonconvex_admm/polish.hpp"
#include "turboadmm/problem/obstacle.hpp"
#include "sqp/outer_loop_common.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/scenarios/families.hpp"

namespace turboadmm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kClippedPeriodsToGrow = 2;
constexpr int kStallWindowPeriods = 10;  // periods over which the residual must fall by 10%
constexpr int kMaxPeriodGrowth = 16;     // periods grow up to 16 K
constexpr double kStallResidual = 10.0;  // … only while the residual is above 10× its tolerance
// polish_after_stall: a stalled QP's residual is watched over at least kTailWindow iterations;
// the polish is tried once its rate says tolerance is more than kLongTail iterations away (a
// polish round costs some 150–200 tail iterations at 20 agents, ~10 at 30).
constexpr int kTailWindow = 100;
constexpr double kLongTail = 500.0;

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

}  // namespace

namespace detail {

// The safeguard of type-II Anderson acceleration (Zhang, O'Donoghue & Boyd 2020, simplified):
// an accelerated point is kept only while the fixed-point residual ‖T z − z‖ keeps falling;
// otherwise the loop goes back to the last plain ADMM step and forgets the history.
// The vector work runs in the thread team, one segment per chunk of active pairs (anderson.hpp):
// the pair phase gathers each pair's z and T z and absorbs its chunk (step_chunk), the serial
// part decides (accelerate), and the next iteration's preparation phase writes the decided point
// back into the pairs (prepare_chunk) before any agent reads them.
class SafeguardedAnderson {
 public:
  // The pair phase's unit: consecutive active pair slots whose state segments add up to about
  // kChunkLength entries (long enough for the vector operations, short enough to share the
  // work evenly); partial sums are added in chunk order.
  static constexpr Eigen::Index kChunkLength = 256;

  SafeguardedAnderson(Eigen::Index capacity, int pairs, int memory)
      : memory_(memory),
        aa_(capacity, memory),
        z_(capacity),
        tz_(capacity),
        plain_(capacity),
        partials_(static_cast<Eigen::Index>(pairs) * aa_.partial_size()),
        sum_(aa_.partial_size()) {
    chunk_first_.reserve(static_cast<size_t>(pairs) + 1);
  }
  bool enabled() const { return memory_ > 0; }
  int memory() const { return memory_; }
  void reset() {
    aa_.reset();
    started_accelerated_ = false;
    previous_residual_ = kInf;
    pending_ = Pending::None;
  }
  // … after the active copies changed: the engine's state has new segments.
  void reset(const detail::AdmmEngine& engine) {
    reset();
    aa_.reset(engine.state_size());
    const int slots = engine.active_pair_count();
    chunk_first_.assign(1, 0);
    for (int slot = 1; slot < slots; ++slot)
      if (engine.segment_offset(slot) - engine.segment_offset(chunk_first_.back()) >= kChunkLength)
        chunk_first_.push_back(slot);
    if (slots > 0) chunk_first_.push_back(slots);  // no active pair: no chunk
  }
  int chunks() const { return static_cast<int>(chunk_first_.size()) - 1; }
  void begin_step() {
    if (enabled()) aa_.begin_step();
  }
  // The pair phase for chunk c of the active pair slots (any thread): each pair's update
  // between the gathers of its z and T z, then the chunk's part of Anderson's vector work.
  void step_chunk(detail::AdmmEngine& engine, int c, const Linearization& lin) {
    const int first = chunk_first_[c], last = chunk_first_[c + 1];
    if (!enabled()) {
      for (int slot = first; slot < last; ++slot) engine.update_active_pair(slot, lin);
      return;
    }
    for (int slot = first; slot < last; ++slot) {
      const Eigen::Index o = engine.segment_offset(slot);
      const PairConsensus::StepRecord record{z_.data() + o, tz_.data() + o};
      engine.update_active_pair(slot, lin, &record);
    }
    const Eigen::Index o = engine.segment_offset(first), length = engine.segment_offset(last) - o;
    aa_.absorb(o, length, z_.data() + o, tz_.data() + o, partials_.data() + c * aa_.partial_size());
  }
  // Serial, after the step: keep or reject it, and the next point (written by prepare_chunk).
  // Returns whether the step was rejected.
  bool accelerate() {
    if (!enabled()) return false;
    const int P = aa_.partial_size();
    sum_.setZero();
    for (int c = 0; c < chunks(); ++c)  // in chunk order: thread-count independent
      sum_ += partials_.segment(static_cast<Eigen::Index>(c) * P, P);
    const double residual = std::sqrt(sum_[0]);
    // Only an extrapolated start can be blamed for a residual increase: a step from a plain
    // point is what ADMM itself does, and redoing it would repeat it exactly.
    if (started_accelerated_ && residual > previous_residual_) {
      reset();
      pending_ = Pending::Restore;  // back to the last plain step
      return true;
    }
    previous_residual_ = residual;
    aa_.commit(sum_.data());
    std::swap(plain_, tz_);  // this step's T z is the last plain step now
    started_accelerated_ = aa_.columns() > 0;
    pending_ = started_accelerated_ ? Pending::Propose : Pending::None;  // None: the state is T z already
    return false;
  }
  bool pending() const { return pending_ != Pending::None; }
  // The preparation phase for chunk c (any thread): the decided point into the pairs.
  void prepare_chunk(detail::AdmmEngine& engine, int c) {
    const int first = chunk_first_[c], last = chunk_first_[c + 1];
    const Eigen::Index o = engine.segment_offset(first), length = engine.segment_offset(last) - o;
    const double* point = plain_.data();
    if (pending_ == Pending::Propose) {
      aa_.propose(o, length, plain_.data() + o, z_.data() + o);  // z_: scratch until the next gather
      point = z_.data();
    }
    for (int slot = first; slot < last; ++slot) engine.scatter_pair(slot, point + engine.segment_offset(slot));
  }

 private:
  enum class Pending { None, Propose, Restore };
  int memory_;
  detail::AndersonAccelerator aa_;
  Vector z_, tz_, plain_;  // the state's first aa_.size() entries; storage fits every copy
  Vector partials_, sum_;  // per chunk, aa_.partial_size() each
  std::vector<int> chunk_first_;  // chunk c: active slots [chunk_first_[c], chunk_first_[c + 1])
  bool started_accelerated_ = false;  // the step just taken started from an extrapolated point
  Pending pending_ = Pending::None;
  double previous_residual_ = kInf;
};

}  // namespace detail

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
  if (settings_.between_samples) between_sample_margin(problem);  // throws for agents it cannot serve
  engine_ = std::make_unique<detail::AdmmEngine>(problem_, admm_);
  engine_->set_between_samples(settings_.between_samples);
  polish_.reset();  // built at its first use (AdmmLoopSettings::polish, polish_after_stall)
  anderson_.reset();  // sized for the new engine at the first run
  // Reachability is per sample; with the interval rows a copy can matter through its chords.
  if (settings_.admm_loop.exclude_unreachable_copies && !settings_.between_samples)
    engine_->exclude_unreachable_copies(settings_.admm_loop.pair_join_distance);
  info_ = AdmmInfo{};
  info_.threads = engine_->threads();
  setup_time_s_ = t0.seconds();
}

void NonconvexAdmmSolver::set_time_limit(double seconds) { settings_ = settings_.with_time_limit(seconds); }
void NonconvexAdmmSolver::update_settings(const SqpSettings& settings) {
  settings.validate();
  if (engine_ && settings.between_samples != settings_.between_samples)
    throw InvalidInputError("settings.between_samples", "is fixed at setup(): set it up again");
  settings_ = settings;
}

void NonconvexAdmmSolver::update(const ProblemParameters& parameters) {
  const detail::Stopwatch t0;
  if (!engine_) throw InvalidInputError("update", "called before a successful setup()");
  // Checked first (throws with problem_ unchanged); a start a solved plan can reach is accepted.
  apply_parameters(problem_, parameters, settings_.collision_tolerance);
  // warnings_ stay: diagnose() looks at the structure only (A, B, C, Q, R, Q_T), not x0 or r.
  engine_->update_parameters();  // the unreachable copies too, from the new starts
  polish_.reset();  // its condensed QPs hold x0 and the references: rebuilt at its next use
  setup_time_s_ = t0.seconds();
}

namespace {

// Agent i alone with the obstacles (no pairs): the problem its obstacle warm start solves.
Problem alone_with_obstacles(const Problem& p, int i) {
  Problem q;
  q.agents = {p.agents[static_cast<size_t>(i)]};
  q.horizon = p.horizon;
  q.d_safe = p.d_safe;
  q.obstacles = p.obstacles;
  return q;
}

bool passes_through_obstacle(const Problem& p, int i, const Trajectory& reference) {
  const AgentModel& a = p.agents[static_cast<size_t>(i)];
  for (int t = 1; t <= p.horizon; ++t)
    for (const Obstacle& o : p.obstacles)
      if (obstacle_distance(o, a.C * reference.states[static_cast<size_t>(i)].col(t)) < p.radius(i)) return true;
  return false;
}

}  // namespace

// AdmmLoopSettings::obstacle_warm_start: the reference, with each agent whose reference passes
// through an obstacle replaced by its own solution alone among the obstacles (where solved).
Trajectory NonconvexAdmmSolver::obstacle_warm_start(const Trajectory& reference, int& planned) const {
  planned = 0;
  Trajectory start = reference;
  if (problem_.obstacles.empty() || !settings_.admm_loop.obstacle_warm_start) return start;
  SqpSettings alone = settings_;
  alone.admm_loop.obstacle_warm_start = false;  // the single-agent solve starts from its reference
  AdmmSettings one_thread = admm_;
  one_thread.threads = 1;
  for (int i = 0; i < problem_.num_agents(); ++i) {
    if (!passes_through_obstacle(problem_, i, reference)) continue;
    NonconvexAdmmSolver solver(one_thread, alone);
    solver.setup(alone_with_obstacles(problem_, i));
    const SqpResult r = solver.solve();
    if (!is_solved(r.status)) continue;  // the reference it is
    start.states[static_cast<size_t>(i)] = r.trajectory.states.front();
    start.inputs[static_cast<size_t>(i)] = r.trajectory.inputs.front();
    ++planned;
  }
  return start;
}

SqpResult NonconvexAdmmSolver::solve() {
  if (!engine_) return detail::invalid_result(name(), "solve() called before a successful setup()");
  const detail::Stopwatch clock;
  int planned = 0;
  const Trajectory start = obstacle_warm_start(reference_trajectory(problem_), planned);
  const double warm_start_s = clock.seconds();
  SqpResult r = solve(start);
  r.solve_time_s += warm_start_s;  // the single-agent solves are part of this one
  if (planned > 0) {
    char ms[32];
    std::snprintf(ms, sizeof ms, "%.1f", 1e3 * warm_start_s);
    r.message += " (started from " + std::to_string(planned) + " agent(s)' paths planned alone among the obstacles, " +
                 ms + " ms)";
  }
  return r;
}

SqpResult NonconvexAdmmSolver::solve(const Trajectory& initial_guess) { return solve(initial_guess, DualStart::Zero); }

SqpResult NonconvexAdmmSolver::solve(const Trajectory& initial_guess, DualStart duals) {
  const detail::Stopwatch t0;
  if (!engine_) return detail::invalid_result(name(), "solve() called before a successful setup()");
  if (const std::string e = detail::trajectory_shape_error(problem_, initial_guess); !e.empty())
    return detail::invalid_result(name(), "initial_guess: " + e);
  std::vector<AdmmIterationRecord> history = std::move(info_.history);  // its capacity: no allocation
  history.clear();
  info_ = AdmmInfo{};
  info_.history = std::move(history);
  info_.threads = engine_->threads();
  std::exception_ptr observer_error;
  SqpResult r = run(initial_guess, /*hard=*/false, settings_.elastic_weight, duals, settings_.time_limit_s, 0.0,
                    observer_error);
  const bool retry = settings_.admm_loop.rest_fallback && !is_solved(r.status) && r.status != Status::TimeLimit &&
                     r.status != Status::Interrupted && r.status != Status::PrimalInfeasible &&
                     rest_witness_failure(problem_).empty();
  if (retry) {
    const double started = t0.seconds();
    SqpResult from_rest = run(rest_trajectory(problem_), /*hard=*/true, kInf, DualStart::Zero,
                              settings_.time_limit_s - started, started, observer_error);
    from_rest.history.insert(from_rest.history.begin(), r.history.begin(), r.history.end());
    for (size_t k = 0; k < from_rest.history.size(); ++k) from_rest.history[k].iteration = static_cast<int>(k) + 1;
    from_rest.iterations = static_cast<int>(from_rest.history.size());
    from_rest.message += " (from rest with hard pair sets, after the run from the initial guess ended " +
                         std::string(to_string(r.status)) + ": " + r.message + ")";
    r = std::move(from_rest);
  }
  if (observer_error) std::rethrow_exception(observer_error);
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

// The solve's observer as a run sees it: the callback, the solve's seconds before this run,
// and where an exception it throws is kept.
struct Observation {
  const SolveObserver& observer;
  double started;
  std::exception_ptr& error;
};

// One run of the loop from one starting trajectory. The thread team (run_iterations) calls the
// parallel agent and pair updates of the engine, then after_iteration() in one thread:
// everything in here but those updates is serial.
class LoopRun {
 public:
  LoopRun(detail::AdmmEngine& engine, const SqpSettings& settings, const AdmmSettings& admm, AdmmInfo& info,
          const Trajectory& start, double elastic_weight, DualStart duals, double time_left,
          const std::function<void(int)>& probe, std::unique_ptr<detail::ActiveSetPolish>& polish,
          detail::SafeguardedAnderson& anderson, Observation observation)
      : time_left_(std::min(time_left, admm.time_limit_s)),
        best_(time_left_, static_cast<bool>(observation.observer)),
        probe_(probe),
        observation_(observation),
        polish_(polish),
        w_(engine),
        p_(engine.problem()),
        settings_(settings),
        loop_(settings.admm_loop),
        admm_(admm),
        info_(info),
        anderson_(anderson),
        first_iteration_(info.iterations),
        period_length_(settings.admm_loop.relinearize_every),
        next_period_end_(period_length_) {
    lin_ = linearize_pairs(p_, start, settings_.first_linearization(p_));
    if (settings_.between_samples) add_interval_rows(p_, start, lin_, settings_.first_linearization(p_));
    lin_.elastic_weight = elastic_weight;
    initial_elastic_weight_ = elastic_weight;
    tie_breaks_ = lin_.tie_breaks;
    linearized_at_ = min_separation(p_, start).clearance();
    if (duals == DualStart::Zero)
      w_.activate_copies_near(start, loop_.pair_leave_distance);
    else
      w_.keep_active_copies(duals == DualStart::ShiftedPrevious);
    w_.reset_consensus(lin_, start, duals);
    anderson_.reset(w_);
    // The residual history grows by one record per iteration: no reallocation inside the loop.
    if (admm_.record_history) info_.history.reserve(info_.history.size() + loop_.max_iterations);
  }

  SqpResult run(const std::string& backend) {
    r_.backend = backend;
    r_.outer = OuterLoop::Admm;
    const int N = w_.num_agents();
    detail::PhaseClock phases(t0_);  // agents: with the preparation phase; pairs: with Anderson's absorb
    const int solo_after = detail::run_iterations(
        w_.threads(), N, [&] { return anderson_.chunks(); },
        [&](int) { anderson_.begin_step(); }, [&](int i, int k) { w_.update_agent(i, k == 1); },
        [&] { phases.agents_done(); }, [&](int c, int) { anderson_.step_chunk(w_, c, lin_); },
        [&](int k) {
          phases.pairs_done();
          const bool stop = after_iteration(k);
          phases.iteration_done(info_);
          if (probe_) probe_(k);
          return stop;
        },
        [&] { return anderson_.pending(); }, [&](int c, int) { anderson_.prepare_chunk(w_, c); }, &board_);
    if (solo_after > 0 && info_.single_thread_from == 0) info_.single_thread_from = first_iteration_ + solo_after;
    finish();
    return std::move(r_);
  }

  std::vector<Vector> multipliers() const {
    return polished_.accepted ? polished_.multipliers : w_.pair_multipliers(lin_);
  }

 private:
  // The serial part of iteration k; true to stop.
  bool after_iteration(int k) {
    const detail::AgentTally tally = w_.tally_agents();
    count(k, tally);
    conv_ = w_.reduce_residuals();
    period_clipped_ = period_clipped_ || conv_.shortfall > 0.0;
    if (admm_.record_history)
      info_.history.push_back({conv_.primal, conv_.dual, tally.qp_iterations, tally.maps_built});
    if (tally.failed_agent >= 0) return stop_with(k, w_.agent_failure_status(tally.failed_agent),
                                                   w_.agent_failure_message(tally.failed_agent, k));
    if (conv_.converged() && normals_consistent() && copies_settled() && at_kkt_point(k)) return true;
    if (k >= loop_.max_iterations)
      return stop_with(k, Status::MaxIterations,
                       "ADMM iteration limit (" + std::to_string(loop_.max_iterations) + ") reached");
    if (t0_.seconds() > time_left_) return stop_with(k, Status::TimeLimit, "time limit");  // finish() words it
    if (qp_by_qp_ ? conv_.converged() : k == next_period_end_)
      return (loop_.polish && polished(k)) || end_period(k) || observed_stop(k);
    // Stalled (QP by QP), the polish is also tried at every K-th iteration: those QPs' ADMM
    // tails are the longest, and the stop waits for a period end only at their convergence.
    if (qp_by_qp_ && k % loop_.relinearize_every == 0 && (loop_.polish || (loop_.polish_after_stall && long_tail(k))) &&
        polished(k))
      return true;
    if (observed_stop(k)) return true;
    accelerate();
    return false;
  }

  // The observer after iteration k, at a period's end (a new history entry) or at every
  // observe_every-th ADMM iteration of the solve. True when it stops the solve.
  bool observed_stop(int k) {
    if (!observation_.observer) return false;
    SolveProgress progress;
    if (r_.history.size() > observed_periods_) {
      progress = period_progress();
    } else if (settings_.observe_every > 0 && info_.iterations % settings_.observe_every == 0) {
      progress = iterate_progress();
    } else {
      return false;
    }
    if (!detail::observer_stops(observation_.observer, progress, observation_.error)) return false;
    const std::string message = "interrupted";  // finish() words it
    return period_.start_iteration > k ? stop_with_message(Status::Interrupted, message)
                                       : stop_with(k, Status::Interrupted, message);
  }

  SolveProgress period_progress() {
    observed_periods_ = r_.history.size();
    return detail::outer_iteration_progress(OuterLoop::Admm, r_.history.back(), elapsed(), info_.iterations, &info_);
  }

  // The agents' trajectory now, measured as a period's end would be (and offered as the best).
  SolveProgress iterate_progress() {
    SqpIterationInfo it;
    const Trajectory point = w_.agent_trajectory();
    detail::measure_iterate(p_, point, f_prev_, it, board_);
    it.iteration = static_cast<int>(r_.history.size());
    it.qp.primal_residual = conv_.primal;
    it.qp.dual_residual = conv_.dual;
    it.elastic_weight = lin_.elastic_weight;
    best_.offer(p_, settings_, point, it);
    SolveProgress progress = detail::outer_iteration_progress(OuterLoop::Admm, it, elapsed(), info_.iterations, &info_);
    progress.event = ProgressEvent::AdmmIterations;
    progress.iteration = nullptr;
    return progress;
  }

  double elapsed() const { return observation_.started + t0_.seconds(); }

  // Whether the stalled QP's residual (the larger of primal and dual over their tolerances),
  // at its rate since the tail's watch began, is more than kLongTail iterations from tolerance.
  // The watch starts anew with each QP and whenever the residual rises.
  bool long_tail(int k) {
    const double r = std::max(conv_.primal / conv_.primal_tol, conv_.dual / conv_.dual_tol);
    if (tail_start_ == 0 || r > tail_residual_) {
      tail_start_ = k;
      tail_residual_ = r;
      return false;
    }
    if (k - tail_start_ < kTailWindow || r <= 1.0) return false;
    const double rate = std::pow(r / tail_residual_, 1.0 / (k - tail_start_));  // per iteration
    return rate >= 1.0 || std::log(r) / -std::log(rate) > kLongTail;
  }

  // The active-set polish (polish.hpp) at a period's end, once ADMM is near its tolerances: the
  // convexified QP solved exactly on ADMM's working sets, re-linearized at its solution and solved
  // again until the normals are consistent. True (stop, solved) only at a certified KKT point of
  // the last QP that passes the problem's checks; otherwise nothing changes and ADMM goes on.
  bool polished(int k) {
    // The polish solves rows of one normal per copy; the interval rows are not among them.
    // Nor does it know the obstacle rows (the agents' own): with obstacles, ADMM ends the solve.
    if (conv_.shortfall > 0.0 || lin_.has_intervals() || lin_.has_obstacles()) return false;
    const double f = loop_.polish_residual;
    if (conv_.primal > f * conv_.primal_tol || conv_.dual > f * conv_.dual_tol) return false;
    const double margin = w_.margin();
    std::vector<detail::PairRow> rows, active;
    for (int e = 0; e < w_.num_pairs(); ++e)
      for (int t = 1; t <= p_.horizon; ++t) {
        if (!w_.copy_active(e, t)) continue;
        rows.push_back({e, t});
        const PairConsensus& c = w_.pair(e);
        const double gap = lin_.normals[e].col(t - 1).dot(c.a.col(t - 1) - c.b.col(t - 1));
        const double d = w_.pair_distance(e);
        if (gap <= d + 1e-9 * (1.0 + d)) active.push_back({e, t});  // the projection holds it there
      }
    // Only once the guess held still over a period (a moving one is seldom right yet), and after
    // a failed attempt only every 2nd, 4th, … period end (where its working sets keep moving,
    // each attempt costs some ten iterations).
    const bool settled = active == last_polish_guess_;
    last_polish_guess_ = active;
    if (!settled || --polish_wait_ > 0) return false;
    ++info_.polish_attempts;
    polish_wait_ = polish_backoff_;  // if this one fails
    polish_backoff_ *= 2;
    Linearization lin = lin_;
    Trajectory guess = w_.agent_trajectory();
    // The rows' dual starts from ADMM's own multipliers: rows where they vanish start at λ = 0.
    detail::PolishWarmStart warm;
    const std::vector<Vector> estimate = w_.pair_multipliers(lin_);
    double largest = 0.0;
    for (const detail::PairRow& r : active) largest = std::max(largest, estimate[r.pair][r.step - 1]);
    for (const detail::PairRow& r : active)
      warm.dual_state.push_back(estimate[r.pair][r.step - 1] <= 1e-3 * largest ? -1 : 0);
    for (int round = 0; round < loop_.polish_rounds; ++round) {
      detail::PolishResult result = polisher().solve(lin, margin, rows, active, guess, warm);
      ++info_.polish_rounds;
      if (!result.accepted) return false;
      if (normals_consistent_at(lin, result)) {
        // Copies out of the consensus carry no multiplier; the check confirms they keep d_safe.
        if (!detail::solution_check_failure(p_, settings_, result.trajectory).empty()) return false;
        polished_ = std::move(result);
        info_.polished = true;
        return stop_with(k, Status::Solved,
                         "converged: active-set polish (an exact KKT point of the convexified QP), normals "
                         "consistent, collision-free");
      }
      const double mu = lin.elastic_weight;
      lin = linearize_pairs(p_, result.trajectory);
      lin.elastic_weight = mu;
      guess = std::move(result.trajectory);
    }
    return false;
  }

  // normals_consistent() at a polished point: its own positions and exact multipliers.
  bool normals_consistent_at(const Linearization& lin, const detail::PolishResult& r) const {
    double drift = 0.0, largest = 0.0;
    for (int e = 0; e < w_.num_pairs(); ++e) {
      const AgentPair& pair = p_.pairs[e];
      const AgentModel &ai = p_.agents[pair.i], &aj = p_.agents[pair.j];
      for (int t = 1; t <= p_.horizon; ++t) {
        const double lambda = r.multipliers[e][t - 1];
        if (lambda == 0.0) continue;
        largest = std::max(largest, lambda);
        const Vector gap = ai.C * r.trajectory.states[pair.i].col(t) - aj.C * r.trajectory.states[pair.j].col(t);
        const double distance = gap.norm();
        if (distance > 1e-9) drift = std::max(drift, lambda * (lin.normals[e].col(t - 1) - gap / distance).norm());
      }
    }
    return drift <= loop_.stationarity_tolerance + loop_.stationarity_tolerance_rel * largest;
  }

  // Where multipliers act, the normals in use are the consensus' own to tolerance.
  bool normals_consistent() const {
    const detail::NormalDrift pairs = w_.stationarity_drift(lin_), obstacles = w_.obstacle_drift();
    const double drift = std::max(pairs.drift, obstacles.drift);
    const double largest = std::max(pairs.largest_multiplier, obstacles.largest_multiplier);
    return drift <= loop_.stationarity_tolerance + loop_.stationarity_tolerance_rel * largest;
  }

  void count(int k, const detail::AgentTally& tally) {
    info_.iterations = first_iteration_ + k;
    tally.add_to(info_);
    period_.inner_iterations += tally.qp_iterations;
    period_.fallbacks += tally.hotstart_fallbacks;
  }

  // ADMM converged with consistent normals: a KKT point of the elastic problem, and of the
  // nonconvex one if no slack is left. True to stop.
  bool at_kkt_point(int k) {
    const bool slack_left = conv_.shortfall > 0.0;
    if (!slack_left) {
      if (!detail::solution_check_failure(p_, settings_, w_.agent_trajectory()).empty()) return false;
      return stop_with(k, Status::Solved,
                       "converged: ADMM residuals within tolerance, normals consistent with the consensus, "
                       "collision-free");
    }
    if (lin_.elastic_weight < settings_.elastic_weight_max) {
      close_period(k, Status::Solved);
      grow_elastic_weight();
      anderson_.reset();
      return false;
    }
    return stop_with(k, Status::LocallyInfeasible,
                     "converged with collision shortfall at the largest elastic weight (" + weight() +
                         "): " + colliding_pairs());
  }

  bool end_period(int k) {
    react_to_stall();
    tail_start_ = 0;  // the next QP's tail is watched afresh
    next_period_end_ = k + period_length_;
    // at_kkt_point() closes the period itself when it raises μ; an entry of 0 iterations would
    // follow when this iteration also ends the period (always so QP by QP).
    if (period_.start_iteration <= k) close_period(k, conv_.converged() ? Status::Solved : Status::Unsolved);
    if (locally_infeasible())
      return stop_with_message(Status::LocallyInfeasible,
                               "the trajectory keeps colliding at the largest elastic weight (" + weight() +
                                   "): " + colliding_pairs());
    if (qp_by_qp_ && conv_.converged() && sqp_rule_met())
      return stop_with_message(Status::Solved,
                               "converged: QP by QP after a stall, objective change below " +
                                   number(settings_.objective_tolerance) + " (relative), collision-free");
    // New normals from the plain (projected) step's consensus: with hard pair sets it lies in
    // every half-space, so each new half-space contains it. Normals already consistent where
    // multipliers act: keep the QP and Anderson's history (the tail is one convex QP).
    const bool copies_changed = update_active_copies();
    if (copies_changed || !normals_consistent()) {
      tie_breaks_ = w_.relinearize(lin_);
      w_.relinearize_obstacles(lin_);  // at the agents' own positions
      ++info_.relinearizations;
      linearized_at_ = w_.consensus_clearance();
      anderson_.reset(w_);
    } else {
      accelerate();
    }
    return false;
  }

  // A loop whose residuals stop falling far from tolerance re-linearizes too often for this
  // problem (large N oscillates at K = 10): lengthen the periods, towards the SQP loop's
  // behaviour. Stuck near tolerance (a few × eps: crowds at N ≥ 28, where each re-linearization
  // undoes the last period's progress), re-linearize only once the convexified QP is solved:
  // the SQP loop's rhythm, consensus, duals and Anderson carried. At the largest elastic
  // weight, a stall is the local-infeasibility test's business.
  void react_to_stall() {
    const double residual = std::max(conv_.primal / conv_.primal_tol, conv_.dual / conv_.dual_tol);
    if (!progress_.no_progress(residual, kStallWindowPeriods) || elastic_at_cap()) return;
    const int longest = kMaxPeriodGrowth * loop_.relinearize_every;
    if (residual > kStallResidual && period_length_ < longest)
      period_length_ = std::min(2 * period_length_, longest);
    else
      qp_by_qp_ = true;
  }

  // QP by QP, the SQP loop's own stopping rule: the objective moved by less than
  // objective_tolerance (relative) since the last solved QP, no elastic slack is left, and the
  // agents' trajectory passes the problem's checks. A slow slide of the normals (each QP's
  // solution rotating them a little, crowds with long horizons) otherwise never meets the drift
  // test although nothing changes that a user could see.
  bool sqp_rule_met() {
    const double f = r_.history.back().objective, f_last = last_qp_objective_;
    last_qp_objective_ = f;
    return detail::relative_change(f, f_last) < settings_.objective_tolerance && conv_.shortfall == 0.0 &&
           detail::solution_check_failure(p_, settings_, w_.agent_trajectory()).empty();
  }

  // A clipped pair step moves copies by μ/ρ (20 m at the defaults): clipping in period after
  // period is the signature of a convexification with no collision-free point nearby, where
  // ADMM converges slowly if at all. Raise μ without waiting for convergence. At the cap, a
  // trajectory that keeps colliding while the primal residual stops falling is locally
  // infeasible (ADMM on an infeasible QP: the residual tends to a constant).
  bool locally_infeasible() {
    clipped_periods_ = period_clipped_ ? clipped_periods_ + 1 : 0;
    period_clipped_ = false;
    const bool at_cap = elastic_at_cap();  // before this period's growth
    if (clipped_periods_ >= kClippedPeriodsToGrow && lin_.elastic_weight < settings_.elastic_weight_max) {
      grow_elastic_weight();
      clipped_periods_ = 0;
    }
    const bool colliding = r_.history.back().min_clearance < -settings_.collision_tolerance;
    return at_cap && colliding && stuck_.no_progress(conv_.primal);
  }

  // No copy out of the consensus is near enough to rejoin: the consensus' pair sets are all
  // that can act (else the next period end takes the copy back, and the stop waits for that).
  bool copies_settled() const {
    return !std::isfinite(loop_.pair_leave_distance) || !w_.copy_would_rejoin(loop_.pair_join_distance);
  }

  // Far copies out of the consensus, near ones back in (the engine rebuilds the agents whose
  // Hessians change): the fixed-point map changes, so the caller re-linearizes and resets Anderson.
  bool update_active_copies() {
    const double leave = loop_.pair_leave_distance;
    if (!std::isfinite(leave)) return false;
    const bool escalated = lin_.elastic_weight > initial_elastic_weight_;
    const int changed = w_.update_active_copies(loop_.pair_join_distance, escalated ? kInf : leave, board_);
    info_.copy_changes += changed;
    return changed > 0;
  }

  bool elastic_at_cap() const { return lin_.is_elastic() && lin_.elastic_weight >= settings_.elastic_weight_max; }

  void grow_elastic_weight() {
    lin_.elastic_weight = settings_.grown_elastic_weight(lin_.elastic_weight);
  }

  void accelerate() { info_.anderson_rejections += anderson_.accelerate() ? 1 : 0; }

  static std::string number(double x) {
    std::ostringstream s;
    s << x;
    return s.str();
  }
  std::string weight() const { return number(lin_.elastic_weight); }

  std::string colliding_pairs() const {
    return detail::colliding_pairs_message(p_, w_.agent_trajectory(), settings_.collision_tolerance, 3);
  }

  bool stop_with(int k, Status status, const std::string& message) {
    close_period(k, status == Status::LocallyInfeasible ? Status::Solved : status);
    return stop_with_message(status, message);
  }

  bool stop_with_message(Status status, const std::string& message) {
    r_.status = status;
    r_.message = message;
    return true;
  }

  // Closes the current period into a history entry (objective and checks at the agents' trajectory).
  void close_period(int k, Status qp_status) {
    SqpIterationInfo it;
    it.iteration = static_cast<int>(r_.history.size()) + 1;
    const Trajectory point = polished_.accepted ? polished_.trajectory : w_.agent_trajectory();
    detail::measure_iterate(p_, point, f_prev_, it, board_);
    it.qp.primal_residual = conv_.primal;  // before the offer: the message quotes them
    it.qp.dual_residual = conv_.dual;
    best_.offer(p_, settings_, point, it);
    f_prev_ = it.objective;
    it.tie_breaks = tie_breaks_;
    it.linearization_clearance = linearized_at_;
    it.elastic_weight = lin_.elastic_weight;
    it.qp.status = qp_status;
    it.qp.iterations = k - period_.start_iteration + 1;
    it.qp.inner_iterations = period_.inner_iterations;
    it.qp.hotstart_fallbacks = period_.fallbacks;
    it.qp.primal_residual = conv_.primal;
    it.qp.dual_residual = conv_.dual;
    it.qp.objective = it.objective;
    it.qp_wall_time_s = t0_.seconds() - period_.start_time;
    r_.history.push_back(it);
    period_ = Period{k + 1, 0, 0, t0_.seconds()};
  }

  void finish() {
    conv_.record_exit(info_);
    info_.active_copies = w_.active_copies();
    info_.unreachable_copies = w_.unreachable_copies();
    info_.status = r_.status;
    info_.message = r_.message;
    info_.total_time_s += t0_.seconds();
    r_.iterations = static_cast<int>(r_.history.size());
    r_.trajectory = polished_.accepted ? polished_.trajectory : w_.agent_trajectory();
    r_.qp_time_s = t0_.seconds();
    const std::string what = std::to_string(info_.iterations - first_iteration_) + " ADMM iterations";
    if (r_.status == Status::TimeLimit) best_.finish_time_limit(time_left_, what, r_);
    if (r_.status == Status::Interrupted) best_.finish_interrupted(what, r_);
    // The last period, closed by the stop itself, is shown too (the solve ends whatever it answers).
    if (observation_.observer && r_.history.size() > observed_periods_)
      detail::observer_stops(observation_.observer, period_progress(), observation_.error);
  }

  const double time_left_;              // s from this run's start: SqpSettings' or AdmmSettings' limit
  detail::BestCheckedIterate best_;     // kept with a finite limit: what the run returns at it
  const std::function<void(int)>& probe_;
  Observation observation_;
  size_t observed_periods_ = 0;  // history entries the observer has seen
  // The team's waiting members take the period ends' loops over every pair (run_iterations).
  detail::TaskBoard board_;
  // The solver's polish, built here at its first use: most runs never stall, and its setup
  // (every agent's condensed QP without the ADMM term) would be a cost of every solve.
  const detail::ActiveSetPolish& polisher() {
    if (!polish_) polish_ = std::make_unique<detail::ActiveSetPolish>(p_);
    return *polish_;
  }
  std::unique_ptr<detail::ActiveSetPolish>& polish_;
  detail::PolishResult polished_;  // accepted: where the solve ended
  std::vector<detail::PairRow> last_polish_guess_;  // the pair rows guessed at the last period end
  int polish_wait_ = 0, polish_backoff_ = 2;         // period ends before the next attempt, and after that
  detail::AdmmEngine& w_;
  const Problem& p_;
  const SqpSettings& settings_;
  const AdmmLoopSettings& loop_;
  const AdmmSettings& admm_;
  AdmmInfo& info_;
  const detail::Stopwatch t0_;
  detail::SafeguardedAnderson& anderson_;  // the solver's: its storage outlives the run
  const int first_iteration_;  // iterations of earlier runs of this solve
  Linearization lin_;
  SqpResult r_;
  detail::AdmmConvergence conv_;
  Period period_;
  double f_prev_ = kInf;
  int tie_breaks_ = 0;
  double linearized_at_ = 0.0;   // min clearance at the point the normals came from
  int period_length_, next_period_end_;
  ProgressWindow progress_;      // residuals falling? (else longer periods)
  ProgressWindow stuck_;         // at the largest elastic weight: primal residual falling?
  int clipped_periods_ = 0;      // consecutive periods with a clipped (elastic) pair step
  bool qp_by_qp_ = false;        // periods end when the convexified QP is solved (after a stall)
  int tail_start_ = 0;           // long_tail(): the watch's first iteration (0: none) and residual
  double tail_residual_ = kInf;
  double last_qp_objective_ = kInf;  // objective at the last solved QP of those periods
  double initial_elastic_weight_ = kInf;
  bool period_clipped_ = false;
};

}  // namespace

SqpResult NonconvexAdmmSolver::run(const Trajectory& start, bool hard, double elastic_weight, DualStart duals,
                                   double time_left, double started, std::exception_ptr& observer_error) {
  // Anderson's storage (m differences of the whole pair state: megabytes at N ≥ 14) is kept from
  // solve to solve: a control step's run should not allocate and fault it in anew.
  const int memory = settings_.admm_loop.anderson_memory;
  if (!anderson_ || anderson_->memory() != memory)
    anderson_ = std::make_unique<detail::SafeguardedAnderson>(engine_->state_capacity(), engine_->num_pairs(), memory);
  LoopRun loop(*engine_, settings_, admm_, info_, start, hard ? kInf : elastic_weight, duals, time_left, probe_,
               polish_, *anderson_, Observation{observer_, started, observer_error});
  SqpResult r = loop.run(name());
  multipliers_ = loop.multipliers();
  return r;
}

}  // namespace turboadmm
