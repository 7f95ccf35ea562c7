#pragma once
// One ADMM run for the nonconvex problem (docs/design.md §5): TurboADMM's consensus iteration
// whose pair half-spaces are re-linearized from the current consensus every K iterations,
// carrying consensus and duals, with safeguarded type-II Anderson acceleration and elastic
// pair steps. A peer of SqpSolver: same settings, result, status and history types; the front
// door (turboadmm/solver.hpp) chooses between them.
//
// It stops at a point that is a KKT point of the nonconvex problem to tolerance:
//  1. ADMM primal and dual residuals below the backend's eps (the convexified QP is solved),
//  2. the normals in use agree with the normals at the consensus wherever a pair's multiplier
//     is nonzero (then the QP's KKT conditions are the nonconvex problem's: the linearized
//     constraint has the true constraint's gradient), measured as the largest
//     multiplier × normal drift (objective units per metre) against stationarity_tolerance
//     + stationarity_tolerance_rel × the largest multiplier,
//  3. no elastic slack left, and the agents' trajectory passes the problem's own checks
//     (collision-free at d_safe, boxes, dynamics).
// After a stall (residuals no longer falling), periods end when the convexified QP is solved,
// and the run may also stop by the SQP loop's rule: the objective changed by less than
// settings.objective_tolerance between solved QPs, with 3. (the message says which rule), and
// the active-set polish is tried every K iterations (admm_loop.polish_after_stall): the stop at
// an exact KKT point of the convexified QP whose normals are consistent, with 3.
// Converged with slack left: the elastic weight grows (SqpSettings::elastic_*); at the cap, the
// status is LocallyInfeasible. A failed run from the reference is retried from rest with hard
// pair sets when rest is a feasible point (admm_loop.rest_fallback).

#include <exception>
#include <functional>
#include <memory>

#include "turboadmm/backends/admm/admm_backend.hpp"
#include "turboadmm/sqp/sqp.hpp"

namespace turboadmm {

namespace detail {
class AdmmEngine;
class ActiveSetPolish;
class SafeguardedAnderson;
}

class NonconvexAdmmSolver {
 public:
  // `admm`: the ADMM iteration (ρ, α, eps, threads, variant, …); `settings`: the outer loop's
  // tolerances, elastic weights and settings.admm_loop. Throws InvalidInputError on bad settings.
  NonconvexAdmmSolver(AdmmSettings admm, SqpSettings settings = {});
  ~NonconvexAdmmSolver();
  NonconvexAdmmSolver(const NonconvexAdmmSolver&) = delete;
  NonconvexAdmmSolver& operator=(const NonconvexAdmmSolver&) = delete;

  std::string name() const;  // the ADMM variant's name
  // Same contract as SqpSolver::setup: validation, memory estimate, diagnostics, qpOASES setup.
  void setup(const Problem& problem);
  // A control step: new parameters (x0 and/or references), the same structure; as
  // SqpSolver::update. The engine keeps the agents' qpOASES objects and working sets, condensed
  // Hessians and inverses, working-set maps and Riccati recursions; a solve after update()
  // solves the same problem as a fresh setup() with these parameters would.
  void update(const ProblemParameters& parameters);
  // From the reference (with obstacles: AdmmLoopSettings::obstacle_warm_start's paths first).
  SqpResult solve();
  SqpResult solve(const Trajectory& initial_guess);
  // … with the pair copies' scaled duals from the last solve (DualStart; the retry from rest,
  // if any, starts from zero). MPC: after update() with shifted references,
  // solve(shift_trajectory(problem(), last.trajectory), DualStart::ShiftedPrevious).
  SqpResult solve(const Trajectory& initial_guess, DualStart duals);

  const Problem& problem() const { return problem_; }
  const SqpSettings& settings() const { return settings_; }
  // The next solves' SqpSettings::time_limit_s (> 0, inf: none; InvalidInputError otherwise).
  void set_time_limit(double seconds);
  // The next solves' settings, validated (InvalidInputError, nothing changed); `outer` is ignored.
  void update_settings(const SqpSettings& settings);
  // Called after every period and every SqpSettings::observe_every ADMM iterations of the next
  // solves (sqp/observer.hpp); empty: none.
  void set_observer(SolveObserver observer) { observer_ = std::move(observer); }
  const AdmmSettings& admm_settings() const { return admm_; }
  // The ADMM info of the last solve, over all its iterations (residual history included).
  const AdmmInfo& last_info() const { return info_; }
  // The collision constraints' multipliers at the last solve's point (engine's pair_multipliers:
  // λ_e,t ≥ 0 for pair e = problem().pairs[e] at step t = 1..T, entry t − 1).
  const std::vector<Vector>& pair_multipliers() const { return multipliers_; }
  int threads() const;
  // Diagnostics: called with the iteration number after each ADMM iteration's serial part (one
  // thread, between iterations). The allocation test counts heap allocations per iteration
  // with it; it must not touch the solver. Empty: none.
  void set_iteration_probe(std::function<void(int)> probe) { probe_ = std::move(probe); }

 private:
  struct Attempt;
  // AdmmLoopSettings::obstacle_warm_start; `planned`: the agents whose paths it replaced.
  Trajectory obstacle_warm_start(const Trajectory& reference, int& planned) const;
  // `started`: seconds of this solve before the run (its observer's clock).
  SqpResult run(const Trajectory& start, bool hard, double elastic_weight, DualStart duals, double time_left,
                double started, std::exception_ptr& observer_error);

  AdmmSettings admm_;
  SqpSettings settings_;
  Problem problem_;
  std::unique_ptr<detail::AdmmEngine> engine_;
  std::unique_ptr<detail::ActiveSetPolish> polish_;  // AdmmLoopSettings::polish(_after_stall), built at first use
  std::unique_ptr<detail::SafeguardedAnderson> anderson_;  // the runs' acceleration, sized at the first run
  AdmmInfo info_;
  std::vector<Vector> multipliers_;
  double setup_time_s_ = 0.0;
  std::vector<Diagnostic> warnings_;
  std::function<void(int)> probe_;
  SolveObserver observer_;
};

}  // namespace turboadmm
