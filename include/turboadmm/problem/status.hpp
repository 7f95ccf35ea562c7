#pragma once
// Status codes shared by every solver layer (SQP loop, QP backends, ADMM).

namespace turboadmm {

enum class Status {
  Unsolved,          // no solve attempted yet
  Solved,            // converged to the requested tolerances
  Inaccurate,        // solver stopped with a low-accuracy answer: not a success
  MaxIterations,     // iteration limit reached before convergence
  TimeLimit,         // time limit reached before convergence
  Interrupted,       // stopped by the caller (an observer, sqp/observer.hpp) before convergence
  PrimalInfeasible,  // constraints cannot be satisfied (said of a convex QP only, never of
                     // the nonconvex problem: its convexifications can be infeasible when it is not)
  LocallyInfeasible, // the outer loop converged with collision shortfall left at the largest
                     // elastic penalty: no collision-free point found near this one
  DualInfeasible,    // objective unbounded below
  InvalidInput,      // problem or settings rejected by validation
  NumericalFailure,  // factorization failure, NaN, or other breakdown
};

// Stable lower-case name, used in JSON output and CSV files.
const char* to_string(Status status);

inline bool is_solved(Status status) { return status == Status::Solved; }

}  // namespace turboadmm
