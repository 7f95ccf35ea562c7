#pragma once
// What the two outer loops (SqpSolver, NonconvexAdmmSolver) share: argument checks, the
// memory estimate, the solved gate and the quality measures of a result (internal).

#include <cmath>
#include <exception>
#include <string>

#include "common/loop_runner.hpp"
#include "problem/separation.hpp"
#include "turboadmm/sqp/sqp.hpp"

namespace turboadmm::detail {

// |f − f_prev| / |f_prev|; inf when there is no previous value (f_prev = inf).
double relative_change(double f, double f_prev);
// Quality measures of the returned trajectory, computed from the problem, not the solver.
void measure(const Problem& problem, SqpResult& r);
// An outer iteration's measures of `trajectory`: objective, its relative change from f_prev,
// min separation, obstacle clearance, and the largest violation (collision or obstacle shortfall,
// box excess, dynamics residual).
// The pairs' distances on `runner`'s shares (the thread team's, in the ADMM loop).
void measure_iterate(const Problem& problem, const Trajectory& trajectory, double f_prev, SqpIterationInfo& it,
                     LoopRunner& runner = serial_runner());

std::string qp_failure_message(int iteration, const QpSolveInfo& qp, const std::string& backend);
SqpResult invalid_result(const std::string& backend, const std::string& message);
// Empty when the trajectory has the problem's agents and shapes, finite.
std::string trajectory_shape_error(const Problem& p, const Trajectory& traj);
// Throws InvalidInputError when the solve's estimated memory exceeds `limit_bytes` (0: none).
void check_memory(const Problem& problem, double limit_bytes);
// A converged loop earns Solved only if the trajectory passes the problem's own checks.
void gate_solved(const Problem& problem, const SqpSettings& settings, SqpResult& r);
// The problem's own checks at the settings' tolerances: empty when `trajectory` passes.
std::string solution_check_failure(const Problem& problem, const SqpSettings& settings, const Trajectory& trajectory);
// The best iterate of a solve that passes the problem's checks (lowest objective), kept only
// when the solve can be stopped early (a time limit, an observer): there it is what the solve returns.
class BestCheckedIterate {
 public:
  BestCheckedIterate(double time_limit_s, bool observed) : active_(std::isfinite(time_limit_s) || observed) {}
  // `it`: the iteration's measures of `trajectory` (measure_iterate); checked only if it could win.
  void offer(const Problem& problem, const SqpSettings& settings, const Trajectory& trajectory,
             const SqpIterationInfo& it);
  // r stopped by the time limit (`limit` s) after `what` ("12 SQP iterations"): its trajectory
  // becomes the best iterate and the message says so, or that none passed (r keeps its last).
  void finish_time_limit(double limit, const std::string& what, SqpResult& r) const;
  // … stopped by the observer (status Interrupted), likewise.
  void finish_interrupted(const std::string& what, SqpResult& r) const;

 private:
  void finish_early(Status status, const std::string& reason, SqpResult& r) const;
  bool active_;
  bool found_ = false;
  Trajectory trajectory_;
  SqpIterationInfo info_;
};

// The observer's view of an outer iteration's history entry.
SolveProgress outer_iteration_progress(OuterLoop loop, const SqpIterationInfo& it, double elapsed_s,
                                       long admm_iterations, const AdmmInfo* admm);
// Calls `observer` (when set): true when it asks to stop. An exception it throws is kept in
// `error` (the first one) and stops the solve; the caller rethrows it once the loop has ended
// (the ADMM loop calls observers inside its thread team, which an exception must not leave).
bool observer_stops(const SolveObserver& observer, const SolveProgress& progress, std::exception_ptr& error);

// The pairs closer than d_safe − tolerance, worst first (at most `max_pairs`), each with its
// first and last offending step and closest distance: "agents 0 and 1 at steps 9-12 stay
// 0.976 m apart (d_safe 2)". For a locally_infeasible message.
std::string colliding_pairs_message(const Problem& p, const Trajectory& traj, double tolerance, int max_pairs);

}  // namespace turboadmm::detail
