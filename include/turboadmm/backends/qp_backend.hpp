#pragma once
// The interface between the SQP loop and whatever solves its convexified QP:
// centralized solvers (OSQP, ProxQP, …) and the ADMM decomposition (admm/admm_backend.hpp).
// A backend is set up once per problem and keeps its state (factorizations,
// warm starts) across the SQP iterations that call solve().

#include <memory>
#include <string>
#include <vector>

#include "turboadmm/convexification/linearization.hpp"
#include "turboadmm/problem/status.hpp"

namespace turboadmm {

struct AdmmInfo;  // backends/admm/admm_backend.hpp

struct QpSolveInfo {
  Status status = Status::Unsolved;
  std::string solver_status;  // the solver's own status text, for diagnostics
  long iterations = 0;        // the solver's iteration count
  double setup_time_s = 0.0;  // assembly + factorization/setup inside this call
  double solve_time_s = 0.0;  // solver's iterations inside this call
  double primal_residual = 0.0;  // as reported by the solver
  double dual_residual = 0.0;
  double objective = 0.0;        // of the convex QP, constants included
  long inner_iterations = 0;     // ADMM backends: qpOASES working-set iterations, all agents
  int hotstart_fallbacks = 0;    // ADMM backends: failed hotstarts redone by a fresh init()
};

struct QpSolveResult {
  Trajectory trajectory;  // meaningful only when info.status is Solved
  QpSolveInfo info;
  // Centralized solution in QpLayout order and its multipliers (kkt.hpp convention);
  // empty for backends that do not form the centralized QP.
  Vector primal, row_duals, bound_duals;
};

class QpBackend {
 public:
  virtual ~QpBackend() = default;
  virtual std::string name() const = 0;
  // Called once per problem, after validation. The problem outlives the backend's use of it.
  virtual void setup(const Problem& problem) = 0;
  // The problem set up last (the same object) has new parameters — x0, references
  // (problem/parameters.hpp) — and the same structure: keep whatever does not depend on them.
  // The default sets up again (correct for any backend; those that can keep more override it).
  virtual void update(const Problem& problem) { setup(problem); }
  // Solve the QP convexified by `linearization`; `linearization_point` may serve as a warm start.
  virtual QpSolveResult solve(const Linearization& linearization,
                              const Trajectory& linearization_point) = 0;
  // ADMM backends: the last solve's ADMM info (residual history, phase times); else nullptr.
  virtual const AdmmInfo* admm_info() const { return nullptr; }
};

}  // namespace turboadmm
