#pragma once
// The ADMM iteration shared by the two loops that drive it (internal):
//  - AdmmBackend (backends/admm/admm_backend.hpp): ADMM on one convexified QP, inside the SQP loop;
//  - NonconvexAdmmSolver (nonconvex_admm/nonconvex_admm.hpp): one ADMM run whose pair normals
//    are re-linearized from the consensus as it goes.
// Agent updates write only their AgentData and pair updates only their PairConsensus, so the
// callers run them in OpenMP loops; everything else here is serial.

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/loop_runner.hpp"
#include "common/stopwatch.hpp"
#include "problem/near_pairs.hpp"
#include "turboadmm/backends/admm/admm_backend.hpp"
#include "turboadmm/problem/parameters.hpp"

namespace turboadmm::detail {

// (pair, side): side 0 means the agent is the pair's i, side 1 its j.
struct Incidence {
  int pair;
  int side;
};

// Everything one agent's update writes. Only the thread that updates the agent touches it.
struct AgentData {
  explicit AgentData(AgentQp&& q) : qp(std::move(q)) {}
  AgentQp qp;
  RiccatiSolution lqr;
  Vector g;                 // qpOASES gradient, z order
  Matrix h;                 // its state part, n × T (the Riccati's h_t)
  Matrix states, inputs;    // last QP solution
  Matrix positions;         // C x_t, d_p × T (t = 1..T)
  Matrix consensus_sum;     // Σ over the agent's pair copies of (y − w), d_p × T
  AgentQpOutcome outcome;
  int maps_built = 0;  // by this iteration's update (the map attempt's count: outcome may be qpOASES's)
  bool by_riccati = false;       // the last update took the LQR solution
  bool by_working_set = false;   // … or the solution of qpOASES's last working set
  bool lqr_fresh = false;        // lqr was computed from this iteration's gradient
  bool ever_solved = false;      // some update of this agent succeeded (its feasible set is not empty)
  // Copies changed at some step of this agent: its QP Hessian is rebuilt for the per-step copy
  // counts hessian_degree at its next update (in the parallel phase, not the serial one).
  bool hessian_pending = false;
  Eigen::VectorXi hessian_degree;
  // The Riccati recursion for that Hessian is built only when next needed (AdmmEngine::riccati):
  // the working-set maps answer most updates without it.
  bool riccati_stale = false;
  bool obstacle_rows_pending = false;  // AdmmEngine::set_obstacle_rows changed them: into the QP at the next update
  std::vector<Incidence> active_incidences;  // of the pairs with an active copy (the consensus sum's terms)
};

// The serial part of one iteration: the pairs' residual pieces reduced, against their tolerances.
struct AdmmConvergence {
  double primal = 0.0, dual = 0.0, primal_tol = 0.0, dual_tol = 0.0;
  double shortfall = 0.0;  // largest elastic slack left at the consensus (0 with hard pair sets)
  bool converged() const { return primal <= primal_tol && dual <= dual_tol; }
  void record_exit(AdmmInfo& info) const;  // residuals, tolerances and slack at exit
};

// How far the normals in use are from the consensus' own, where multipliers act.
struct NormalDrift {
  double drift = 0.0;               // max of λ·‖n_used − n(consensus)‖
  double largest_multiplier = 0.0;  // max of λ
};

// What the agent updates of one iteration did, summed over agents.
struct AgentTally {
  long qp_iterations = 0;
  int hotstart_fallbacks = 0, riccati_solutions = 0, working_set_solutions = 0;
  long maps_built = 0;
  int failed_agent = -1;  // first agent whose QP was not solved, −1 if none
  void add_to(AdmmInfo& info) const;  // the counts into the solve's totals
};

// The wall time of an iteration's phases, added into AdmmInfo: the agents up to the barrier
// after them, the pairs up to the next, then the serial part (both loops of the header comment).
class PhaseClock {
 public:
  explicit PhaseClock(const Stopwatch& clock) : clock_(&clock), iteration_start_(clock.seconds()) {}
  void agents_done() { agents_done_ = clock_->seconds(); }
  void pairs_done() { pairs_done_ = clock_->seconds(); }
  void iteration_done(AdmmInfo& info) {
    const double now = clock_->seconds();
    info.agent_time_s += agents_done_ - iteration_start_;
    info.pair_time_s += pairs_done_ - agents_done_;
    info.residual_time_s += now - pairs_done_;
    iteration_start_ = now;
  }

 private:
  const Stopwatch* clock_;
  double iteration_start_, agents_done_ = 0.0, pairs_done_ = 0.0;
};

class AdmmEngine {
 public:
  AdmmEngine(const Problem& problem, const AdmmSettings& settings);

  const Problem& problem() const { return *problem_; }
  const AdmmSettings& settings() const { return settings_; }
  int threads() const { return threads_; }
  int num_agents() const { return static_cast<int>(agents_.size()); }
  int num_pairs() const { return static_cast<int>(pairs_.size()); }
  double margin() const;                // the collision margin (AdmmSettings::margin)
  // Pair e's distance r_i + r_j + the collision margin.
  double pair_distance(int e) const { return pair_distance_[static_cast<std::size_t>(e)]; }
  // μ/ρ: the elastic pair step's largest move (+inf for hard rows).
  double max_move(const Linearization& lin) const;

  // Parallel parts (one agent / one pair per call).
  void update_agent(int i, bool first_of_fresh_solve);
  void update_pair(int e, const Linearization& lin, const PairConsensus::StepRecord* record = nullptr);
  // The pairs with at least one copy in the consensus, in pair order: the pair phase runs over
  // slots 0..active_pair_count() − 1 of this list (a pair with none has nothing to update).
  int active_pair_count() const { return static_cast<int>(active_pairs_.size()); }
  // … with the slot's state segment (see state_size) before and after the step written into
  // record's arrays.
  void update_active_pair(int slot, const Linearization& lin, const PairConsensus::StepRecord* record = nullptr) {
    update_pair(active_pairs_[slot], lin, record);
  }

  // Serial parts.
  // The problem's parameters (x0, references; problem/parameters.hpp) changed in place: the
  // agents' QPs follow them and keep their structure (qpOASES objects and working sets,
  // condensed Hessians and inverses, maps, Riccati recursions); copies left out as unreachable
  // are recomputed from the new starts; the SQP loop's carry-over is dropped.
  void update_parameters();
  // Serial parts.
  // A fresh start: consensus at the projected positions of `point`, duals 0 — or, with
  // `duals`, the scaled duals the pairs hold now (the last run's), as they are or shifted one
  // step (problem/parameters.hpp). Copies out of the consensus keep zeros either way.
  void reset_consensus(const Linearization& lin, const Trajectory& point, DualStart duals = DualStart::Zero);
  AgentTally tally_agents() const;
  AdmmConvergence reduce_residuals() const;
  std::string agent_failure_message(int agent, int iteration) const;
  // The failed agent QP's status. Its feasible set (dynamics, x0, boxes) never changes, only its
  // gradient: "infeasible" after a solved iteration is qpOASES's numerical trouble, not a fact.
  Status agent_failure_status(int agent) const;
  Trajectory agent_trajectory() const;  // the agents' last QP solutions
  const PairConsensus& pair(int e) const { return pairs_[e]; }
  // Normals from the consensus copies a − b (the tie-break normal where they coincide);
  // returns how many took the tie-break. Keeps lin.elastic_weight.
  int relinearize(Linearization& lin) const;
  // … and the interval normals (sub-sample rows), from the same copies: each interval's chord's
  // closest point. Part of relinearize().
  int relinearize_intervals(Linearization& lin) const;
  // The sub-sample rows of pair e under `lin` (none when it has no intervals).
  IntervalRows interval_rows(const Linearization& lin, int e) const;
  // KKT gap of the nonconvex problem left by linearizing with `lin` instead of at the consensus:
  // max over pairs and steps of multiplier × ‖n_used − n(consensus)‖, the multiplier being
  // ρ‖y‖ of the pair's copies (objective units per metre), and the largest multiplier.
  NormalDrift stationarity_drift(const Linearization& lin) const;
  // Sub-sample rows: the largest ‖n_used − n(consensus)‖ of copy t's two intervals (the
  // consensus normal of an interval: its chord's closest point's direction).
  double interval_drift(const Linearization& lin, int e, int t) const;
  // Min over pairs and steps of ‖a − b‖ − d_e (d_e: the pair's distance r_i + r_j, no margin)
  // at the consensus copies (the active ones: the others are farther apart than d + join).
  double consensus_clearance() const;
  // Obstacle rows (Linearization::obstacle_rows; the plan is plan_obstacle_rows(problem), fixed
  // at construction and after update_parameters): `lin`'s normals and offsets go into the
  // agents' QPs at their next updates (in the parallel phase). Throws std::logic_error if
  // `lin` has another plan.
  void set_obstacle_rows(const Linearization& lin);
  // lin's obstacle rows re-linearized at the agents' last QP solutions (their own positions:
  // no consensus), as linearize_obstacles would; then set_obstacle_rows(lin).
  void relinearize_obstacles(Linearization& lin);
  const std::vector<ObstacleRows>& obstacle_rows() const { return obstacle_rows_; }  // in use
  // Obstacle rows' KKT gap as stationarity_drift's: max over rows of λ·‖n_used − n(p)‖, p the
  // agent's last position, λ its QP's multiplier of the row, and the largest λ.
  NormalDrift obstacle_drift() const;

  // λ_e,t ≥ 0 of the pair rows n_e,tᵀ(p_i − p_j) ≥ d from the scaled duals, ρ (y_b − y_a)ᵀn / 2,
  // one T-vector per pair; at a converged point with consistent normals, the multipliers of
  // ‖p_i,t − p_j,t‖ ≥ d_safe in the nonconvex problem.
  std::vector<Vector> pair_multipliers(const Linearization& lin) const;

  // The nonconvex loop's active copies (AdmmLoopSettings::pair_join_distance, _leave_distance): a copy
  // (pair, step) takes part in the consensus only while its two agents are near each other.
  // Far apart, its constraint cannot act, and the copy would only pull the agents towards
  // their previous positions with weight ρ each (N − 1 such pulls damp every agent). At the
  // agents' last QP solutions, active copies more than d + `leave`·d_e apart leave the consensus
  // (w = y = 0, and ρCᵀC leaves the agents' Hessians at that step); inactive ones closer than
  // d + `join`·d_e rejoin it (w = C x, y = 0), d = pair_distance(e), d_e the pair's distance
  // r_i + r_j (`join`, `leave`: in units of it). Agents whose copy count changed
  // at some step get a new Riccati recursion and their QP's Hessian changed (serial). Returns
  // the copies that changed. Every copy is active after construction and after
  // activate_all_copies().
  // The loop over every pair and step runs on `runner`'s shares (the thread team's, in the loop).
  int update_active_copies(double join, double leave, LoopRunner& runner = serial_runner());
  void activate_all_copies();  // … every reachable one (exclude_unreachable_copies)
  // … only the reachable copies whose agents are within pair_distance(e) + `within`·d_e of
  // each other at `point` (the others would leave at the first update_active_copies with that
  // distance as `leave`: their multipliers start at 0); every reachable one for within = inf.
  void activate_copies_near(const Trajectory& point, double within);
  // A warm start (DualStart::Previous / ShiftedPrevious): the copies active at the end of the
  // last run stay active — shifted one step with `shift` (the last step's kept) — less the
  // unreachable ones. The agents' Hessians then change little or not at all, where
  // activate_all_copies() would change every agent's back to all copies.
  void keep_active_copies(bool shift);
  // Copies whose agents provably cannot come within pair_distance(e) + join·d_e of each other at
  // that step (reachable_positions: dynamics, x0, boxes) leave the consensus for good:
  // activation and the join rule skip them (the join rule, at that distance, could never take
  // them back). Returns how many. Only for a loop that checks every pair itself at the end (the
  // nonconvex ADMM loop): the SQP loop's convexified QP keeps every row.
  Eigen::Index exclude_unreachable_copies(double join);
  Eigen::Index unreachable_copies() const { return unreachable_copies_; }
  Eigen::Index active_copies() const { return active_copies_; }
  bool copy_active(int pair, int step) const { return active_[pair][step - 1] != 0; }  // step 1..T
  // Whether some copy out of the consensus has its agents within d + `join`·d_e (it would rejoin).
  bool copy_would_rejoin(double join) const;

  // The ADMM state z = (a, b, y_a, y_b) of every active copy, flattened (for acceleration),
  // one segment per active pair slot, in slot order, laid out as PairConsensus::StepRecord's
  // (per run of active steps: a, b, y_a, y_b blocks); its size with every copy active is the capacity.
  // The pair step writes a slot's segment (update_active_pair's record); scatter_pair sets the
  // slot's copies from one (any thread, its own slots).
  Eigen::Index state_size() const;
  Eigen::Index state_capacity() const;
  Eigen::Index segment_offset(int slot) const { return segment_offsets_[slot]; }
  Eigen::Index segment_length(int slot) const { return segment_offsets_[slot + 1] - segment_offsets_[slot]; }
  void scatter_pair(int slot, const double* segment);

  // Sub-sample rows (SqpSettings::between_samples; Linearization::interval_normals): the join
  // and leave rules measure each copy by its intervals' chords too (a pair far apart at both
  // samples can still cross between them), and no copy is excluded as unreachable.
  void set_between_samples(bool on);
  bool between_samples() const { return between_samples_; }

  // The SQP loop carries consensus and duals over when it linearizes at this engine's last
  // solution (AdmmSettings::carry_over).
  bool is_last_solution(const Trajectory& point) const;
  void set_last_solution(Trajectory solution) { last_solution_ = std::move(solution); }

 private:
  void sum_consensus(int i);
  void build_gradient(int i);
  bool try_working_set(AgentData& d);
  bool try_riccati(int i);
  void solve_with_qpoases(int i, bool first_of_fresh_solve);
  // The agent QP for H_t = Q_t + ρ·degree_t·CᵀC (and its Riccati recursion, lazily).
  void build_agent_hessians(int i, const Eigen::VectorXi& degree);
  // Agent i's recursion, rebuilt first if its Hessian changed; nullptr when it cannot be built.
  const RiccatiRecursion* riccati(int i);
  // After active_ changed: the runs, the count, and the agents whose degrees changed.
  void follow_active_copies();
  std::vector<Eigen::VectorXi> copy_degrees() const;  // per agent, per step: its active copies
  // The period ends' copy rules search the grid of near pairs (problem/near_pairs.hpp) from
  // kNearPairAgents agents on, without sub-sample rows (their chords can pass closer than the
  // samples: those visit every copy); update_every_copy is the scan over every pair and step.
  bool uses_near_pairs() const;
  int update_every_copy(double join, double leave, LoopRunner& runner);
  double largest_pair_distance(double factor) const;  // max over pairs of copy_reach(e, factor)
  double copy_reach(int e, double factor) const;       // pair_distance(e) + factor·d_e
  // The leave rule of an active copy whose agents are `distance2` (squared) apart.
  bool copy_may_leave(int e, int t, double distance2, double leave) const;
  void leave_copy(int e, int t);  // out of the consensus: w = y = 0
  void join_copy(int e, int t);   // back in: w = C x (the agents' last positions), y = 0
  std::vector<const double*>& agent_position_columns(const std::vector<Matrix>& positions) const;
  std::vector<const double*>& last_position_columns() const;  // each agent's last QP positions
  std::unique_ptr<PairIndex> pair_index_;
  std::vector<double> pair_required_;  // per pair, d_e = r_i + r_j
  std::vector<double> pair_distance_;  // per pair, d_e + the collision margin (pair_distance(e))
  double max_pair_required_ = 0.0;     // max over pairs of d_e
  mutable NearPairSearch near_search_;
  mutable std::vector<const double*> position_columns_;
  std::vector<std::pair<int, int>> leaving_scratch_, joining_scratch_;  // update_active_copies: (pair, step)

  const Problem* problem_;
  AdmmSettings settings_;
  int threads_ = 1;
  // riccati_[i]: built at first use and rebuilt after a Hessian change, only by update_agent(i) (riccati())
  std::vector<std::optional<RiccatiRecursion>> riccati_;
  std::vector<Matrix> tracking_;           // −Q_t r_t, n × T: the constant part of h
  std::vector<AgentData> agents_;
  std::vector<PairConsensus> pairs_;
  std::vector<std::vector<unsigned char>> active_;  // per pair, per step: copy in the consensus
  // Per pair, the runs [first, first + count) of consecutive active steps: gather/scatter copy
  // whole column blocks (column-major storage) instead of testing every column.
  std::vector<std::vector<StepRun>> active_runs_;
  Eigen::Index active_copies_ = 0;  // their total, set with them
  std::vector<int> active_pairs_;   // pairs with a copy in the consensus, set with them
  std::vector<Eigen::Index> segment_offsets_;  // per active slot, + the end: the state's segments
  std::vector<std::vector<unsigned char>> reachable_;  // per pair, per step (exclude_unreachable_copies)
  Eigen::Index unreachable_copies_ = 0;
  Matrix dual_scratch_a_, dual_scratch_b_;  // reset_consensus: a pair's duals while it is reset
  std::vector<Matrix> reset_positions_;     // reset_consensus: each agent's positions C x_1..x_T
  double exclusion_join_ = -1.0;  // exclude_unreachable_copies' join (< 0: never called)
  // Per loop share, a pair's squared agent distances per step: update_active_copies' scratch.
  mutable std::vector<double> squared_distance_scratch_;  // copy_would_rejoin (serial) uses share 0's
  void index_active_runs();
  bool between_samples_ = false;
  Matrix start_gaps_;  // between_samples_: per pair, C_i x0_i − C_j x0_j (d_p × pairs)
  void follow_start_gaps();
  // Pair e's relative position p_i − p_j at step 0..T into out (d_p entries): x0's at 0, the
  // consensus copy's where active, the agents' last QP solutions' elsewhere.
  void relative_at(int e, int step, double* out) const;
  // distance2[t] (step t + 1) lowered to the squared chord distances of the intervals before
  // and after that step, from the agents' positions pi, pj (d_p × T) and x0's relative position.
  void lower_to_chords(int e, const Matrix& pi, const Matrix& pj, double* distance2) const;
  // f(e, t) for every copy in the consensus (pair e, step index t), in pair and step order.
  template <class F>
  void for_each_active_copy(F&& f) const {
    for (const int e : active_pairs_)
      for (const StepRun& run : active_runs_[e])
        for (int t = run.first; t < run.first + run.count; ++t) f(e, t);
  }
  std::vector<ObstacleRows> obstacle_rows_;  // per agent, the rows in use (empty without obstacles)
  // Agent i's QP anew (its obstacle plan changed): same Hessian degrees, maps and warm start lost.
  void rebuild_agent_qp(int i);
  bool obstacle_rows_hold(int i, const Matrix& states) const;  // the rows in use at these states (1e-9)
  std::vector<Eigen::VectorXi> built_degree_;  // per agent, per step: copies its Hessian counts (or will, when pending)
  Trajectory last_solution_;
};

}  // namespace turboadmm::detail
