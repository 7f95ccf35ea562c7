#pragma once
// The SQP loop (docs/design.md §2): linearize the collision constraints around the current
// trajectory, solve the convex QP with a backend, repeat until the relative objective
// change is below tolerance and the trajectory is collision-free.

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "turboadmm/backends/qp_backend.hpp"
#include "turboadmm/problem/parameters.hpp"
#include "turboadmm/problem/diagnostics.hpp"
#include "turboadmm/sqp/observer.hpp"

namespace turboadmm {

// Which loop convexifies the nonconvex problem (docs/design.md §5).
enum class OuterLoop {
  Auto,  // Admm for the ADMM backends, Sqp for the centralized ones
  Sqp,   // the paper's: solve each convexified QP to tolerance, re-linearize at its solution
  Admm,  // one ADMM run re-linearizing as it goes (nonconvex_admm/nonconvex_admm.hpp)
};
const char* to_string(OuterLoop loop);  // "auto" / "sqp" / "admm"
OuterLoop outer_loop_from_string(const std::string& name);  // throws InvalidInputError

// Settings of the ADMM outer loop (OuterLoop::Admm); the ADMM iteration's own settings
// (ρ, α, eps, threads) are the backend's AdmmSettings.
struct AdmmLoopSettings {
  int relinearize_every = 10;   // K: ADMM iterations between re-linearizations (K ≤ 3 is unstable at N ≥ 10)
  int anderson_memory = 5;      // type-II Anderson memory; 0 turns acceleration off
  int max_iterations = 20000;   // ADMM iterations in total (AdmmSettings::max_iterations is per QP of the SQP loop)
  // Stop only where multiplier × normal drift (objective units per metre) is below
  // stationarity_tolerance + stationarity_tolerance_rel × the largest multiplier. The relative
  // part is the floor an ADMM solution at eps_abs can reach: its consensus, eps_abs off, tilts
  // each normal by ~eps_abs/d_safe, so an absolute test alone fails wherever multipliers are
  // large (crowds: λ ~ 100–1000 at N ≥ 28) and the loop cycles to its iteration limit.
  double stationarity_tolerance = 1e-3;
  double stationarity_tolerance_rel = 3e-4;
  // A run from the reference that ends unsolved is retried from rest (every agent at x0) with
  // hard pair sets, when rest is a feasible point: it finds the "stay apart" local optimum.
  bool rest_fallback = true;
  // With obstacles, solve() from the reference first plans each agent whose reference passes
  // through an obstacle alone (its own single-agent solve: obstacles, no pairs) and starts the
  // run from those paths: a reference through several obstacles linearizes into half-spaces
  // an agent cannot reach in time (its first QP infeasible, then the rest fallback's slower run).
  // Off by default: warehouse-N (5 seeds, 1 thread, 2026-12-21) N = 12: 409 → 385 ms mean and
  // objectives 5–25× lower (the cold run ends near rest), but N = 20: 4/5 solved (seed 0 at the
  // iteration limit, 13.8 s) against 5/5 without it. The solve's time includes the plans.
  bool obstacle_warm_start = false;
  // Active pair copies (docs/design.md §2.3). A pair's copy at a step leaves the consensus
  // while its two agents are more than d_safe + margin + pair_leave_distance·d_safe apart at
  // their last QP solutions, and rejoins it once they are within d_safe + margin +
  // pair_join_distance·d_safe; checked at every re-linearization. A far copy cannot act: it
  // only pulls both agents towards their previous positions with weight ρ, and N − 1 such
  // pulls damp every agent. pair_leave_distance = inf: every copy always (the paper's consensus).
  double pair_join_distance = 0.5;
  double pair_leave_distance = 2.0;
  // Copies whose agents provably cannot come within d_safe + margin at that step, whatever
  // their trajectories (reachable_positions: x0, dynamics, input and state boxes), stay out of
  // the consensus for the whole solve. The final check still tests every pair.
  bool exclude_unreachable_copies = true;
  // Active-set polish (docs/design.md §2.4; off by default: it cuts ADMM iterations by 15–25 % at
  // crossing-14 but costs as much as it saves so far, see docs/benchmarks.md). Once ADMM's
  // residuals are within polish_residual × their tolerances at a period's end, the convexified QP
  // is solved exactly with the working sets ADMM holds (the agents' boxes at equality, the pair
  // copies on their boundary, refined by primal-dual active-set rounds), re-linearized at that
  // solution and solved again, up to polish_rounds times, until the normals are consistent. The
  // solve stops there, solved, only at a certified KKT point of the last QP that passes the
  // problem's own checks; otherwise ADMM goes on from where it was.
  bool polish = false;
  // … and, with polish off, only once the loop has stalled near tolerance (it then solves QP by
  // QP, see NonconvexAdmmSolver): at every K-th iteration of those tails. ADMM's slowest runs end
  // there (crossing-30: residuals creeping for thousands of iterations), where the polish saves
  // far more than it costs; runs that never stall never pay for it.
  bool polish_after_stall = true;
  double polish_residual = 15.0;
  int polish_rounds = 10;
  void validate() const;  // throws InvalidInputError
};

struct SqpSettings {
  OuterLoop outer = OuterLoop::Auto;
  AdmmLoopSettings admm_loop;
  int max_iterations = 50;
  double objective_tolerance = 1e-4;   // stop: |f_k − f_k−1| < tol·|f_k−1| and collision-free
  // collision-free: every pair ≥ its distance − tol, every agent ≥ its radius − tol from
  // every obstacle
  double collision_tolerance = 1e-6;
  LinearizationOptions linearization;  // widened at the first iteration, see below
  // The first linearization point (the reference) typically collides: two references a few
  // cm apart give a gap direction that is noise, and with velocity boxes the first QP is
  // then infeasible. At the first iteration, pairs closer than
  // reference_tie_break·(pair distance − collision_tolerance)
  // take the tie-break normal (perpendicular to their relative reference velocity: a
  // consistent passing side). 0 turns this off.
  double reference_tie_break = 1.0;
  // Elastic pair rows (Linearization::elastic_weight, docs/design.md §2.2): every QP is
  // feasible. Each solve starts with weight μ = elastic_weight (objective units per metre of
  // shortfall, per pair and step). When the loop has converged but is not collision-free
  // (slacks left), μ grows by elastic_growth, up to elastic_weight_max; if it is still not
  // collision-free there, the status is LocallyInfeasible, naming pairs and steps.
  // elastic_weight = inf: hard rows (the paper's loop; a first QP can then be infeasible).
  double elastic_weight = 100.0;
  double elastic_weight_max = 1e6;
  double elastic_growth = 10.0;
  // The next weight of the escalation: μ·elastic_growth, at most elastic_weight_max.
  double grown_elastic_weight(double weight) const;
  // A "solved" trajectory must pass the problem's own checks, recomputed from the problem
  // (else the status is Inaccurate): separation ≥ d_safe − collision_tolerance, every box
  // kept within bound_tolerance·max(1, |bound|), and every dynamics row within
  // dynamics_tolerance·max(1, |x_t+1|, |A x_t|, |B u_t|) (entrywise: rounding errs relative to
  // the terms of the sum). 1e-4 is above what every backend reaches at its defaults
  // (docs/benchmarks.csv: largest violation of a solved run 6e-5, OSQP at eps_abs = 1e-4).
  double bound_tolerance = 1e-4;
  double dynamics_tolerance = 1e-4;
  // setup() refuses a problem whose estimated solve memory exceeds this (InvalidInputError
  // naming the estimate), before allocating anything big. The estimate is rough: 32 doubles
  // per pair and step, plus each agent's dense condensed QP (solution_check.cpp). 0: no limit.
  double memory_limit_bytes = 8.0 * (1ull << 30);
  // Wall time of a whole solve() (s; inf: none), checked after every QP (SQP loop) or ADMM
  // iteration (ADMM loop). At the limit the status is TimeLimit and the trajectory the best
  // iterate seen that passes the problem's checks above (lowest objective; SQP iterations or
  // the ADMM loop's period ends), the message saying which and what it lacks (it is not a
  // converged point); when none passed, the message says so and the last iterate is returned.
  double time_limit_s = std::numeric_limits<double>::infinity();
  // Sub-sample constraints (docs/design.md §8.3): the pairs keep d_safe along the motion between
  // the samples too, not only at them. Each pair copy keeps the rows of its two intervals (both
  // ends of an interval's chord in one half-space, at d_safe + the curvature margin
  // between_sample_margin: dt²(‖u_i‖max + ‖u_j‖max)/8), and "solved" also requires the
  // between-sample check. Double-integrator agents with finite input boxes only; the ADMM outer
  // loop only (the SQP loop's backends have no interval rows yet: InvalidInputError at setup).
  bool between_samples = false;
  // The ADMM loop calls the solver's observer (sqp/observer.hpp) also after every
  // observe_every-th ADMM iteration (0: after outer iterations only).
  int observe_every = 0;
  void validate() const;               // throws InvalidInputError
  // These settings with time_limit_s = seconds, validated (InvalidInputError, nothing changed).
  SqpSettings with_time_limit(double seconds) const;
  // The linearization options of the first SQP iteration (tie-break widened as above).
  LinearizationOptions first_linearization(const Problem& problem) const;
};

// One iteration of the outer loop: an SQP iteration (one QP), or, for the ADMM loop, one
// re-linearization period (its qp.iterations ADMM iterations, then new normals).
struct SqpIterationInfo {
  int iteration = 0;               // 1-based
  double objective = 0.0;          // true objective of the QP solution
  double objective_change = 0.0;   // relative, vs the previous iteration (inf at the first)
  double min_separation = 0.0;     // m, the distance of the pair with the least clearance
  double min_clearance = 0.0;      // m, min over pairs and steps of distance − pair distance
  // m, min over agents, obstacles and steps of signed distance − r_i (min_obstacle_clearance;
  // +inf without obstacles). The QP keeps its obstacle rows hard, so this is ≥ 0 up to the QP's
  // accuracy.
  double min_obstacle_clearance = std::numeric_limits<double>::infinity();
  // Largest violation of the original problem by the QP solution: collision shortfall
  // max(0, −min clearance), obstacle shortfall, box excess, or dynamics residual.
  double max_violation = 0.0;
  int tie_breaks = 0;              // coincident positions resolved by the tie-break
  double elastic_weight = 0.0;     // μ of the pair rows in this iteration (inf: hard rows)
  // Min clearance (distance − pair distance) at the point the iteration's normals were taken
  // from (the previous QP solution for the SQP loop, the consensus copies for the ADMM loop):
  // ≥ 0 means every half-space contains that point, so the convexified problem is feasible
  // with hard rows. The SQP loop takes the obstacles' clearance into the min too (their
  // half-spaces contain every point that keeps r_i from the obstacle).
  double linearization_clearance = 0.0;
  QpSolveInfo qp;
  double qp_wall_time_s = 0.0;     // backend call, assembly included
};

struct SqpResult {
  Status status = Status::Unsolved;
  OuterLoop outer = OuterLoop::Sqp;  // the loop that ran (history entries are its iterations)
  std::string message;             // why it stopped, in words
  std::string backend;
  Trajectory trajectory;           // last QP solution (labelled by status, even on failure)
  int iterations = 0;              // outer iterations: SQP iterations, or ADMM-loop periods
  double objective = 0.0;
  Separation min_separation;
  double mean_terminal_error = 0.0;
  double dynamics_residual = 0.0;
  double bound_violation = 0.0;
  std::vector<Diagnostic> warnings;  // diagnose(problem) at setup: ill-conditioned data
  double solve_time_s = 0.0;       // wall time of the whole solve, setup included
  double setup_time_s = 0.0;       // validation + backend setup
  double qp_time_s = 0.0;          // sum of backend calls
  std::vector<SqpIterationInfo> history;
};

class SqpSolver {
 public:
  explicit SqpSolver(std::unique_ptr<QpBackend> backend, SqpSettings settings = {});
  // The backend keeps a reference to the solver's copy of the problem: not movable.
  SqpSolver(const SqpSolver&) = delete;
  SqpSolver& operator=(const SqpSolver&) = delete;

  // Validates the problem and settings (throws InvalidInputError), checks the memory estimate
  // against settings.memory_limit_bytes, diagnoses ill-conditioning (SqpResult::warnings)
  // and sets up the backend.
  void setup(const Problem& problem);
  // Solves from the reference trajectory, or from `initial_guess` when given.
  // A control step: new parameters (x0 and/or references, problem/parameters.hpp), the same
  // structure. Checked first (InvalidInputError naming the entry; nothing changes then), then
  // written into problem() and passed to the backend's update(), which keeps its factorizations
  // and working sets where it can. Throws InvalidInputError before a successful setup().
  void update(const ProblemParameters& parameters);
  SqpResult solve();
  SqpResult solve(const Trajectory& initial_guess);

  const Problem& problem() const { return problem_; }
  const SqpSettings& settings() const { return settings_; }
  // The next solves' SqpSettings::time_limit_s (> 0, inf: none; InvalidInputError otherwise).
  void set_time_limit(double seconds);
  // The next solves' settings, validated (InvalidInputError, nothing changed).
  void update_settings(const SqpSettings& settings);
  // Called after every SQP iteration of the next solves (sqp/observer.hpp); empty: none.
  void set_observer(SolveObserver observer) { observer_ = std::move(observer); }
  std::string backend_name() const { return backend_->name(); }

 private:
  std::unique_ptr<QpBackend> backend_;
  SqpSettings settings_;
  SolveObserver observer_;
  Problem problem_;
  bool is_setup_ = false;
  double setup_time_s_ = 0.0;
  std::vector<Diagnostic> warnings_;
};

// Sums over the SQP iterations of a result.
struct SqpTotals {
  long qp_iterations = 0;     // the backends' iterations (ADMM iterations for ADMM backends)
  long inner_iterations = 0;  // qpOASES working-set iterations (ADMM backends)
  long hotstart_fallbacks = 0;
  double qp_wall_time_s = 0.0;
};
SqpTotals iteration_totals(const SqpResult& result);

// One call: Solver(spec, settings) (turboadmm/solver.hpp, either outer loop), validate, set up,
// solve. `spec` is a solver spec (backends/registry.hpp: "turbo", "osqp:eps_abs=1e-5", …). Never throws on bad input or a bad spec:
// the result then has status InvalidInput and the message. A backend that cannot run here
// (MOSEK without a licence) throws SolverUnavailableError: that is not the input's fault.
SqpResult solve(const Problem& problem, const std::string& spec, const SqpSettings& settings = {});

}  // namespace turboadmm
