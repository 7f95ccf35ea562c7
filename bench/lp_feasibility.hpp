#pragma once
// The paper's LP feasibility check (section "HPIPM Convergence Analysis"): is the constraint
// set of a convexified QP — dynamics, boxes, pair half-spaces — non-empty? Solved by GLPK's
// simplex with a zero objective, independently of every QP solver.
#include <string>

#include "turboadmm/backends/centralized/centralized_qp.hpp"

namespace turboadmm::bench {

struct LpFeasibility {
  bool feasible = false;
  std::string glpk_status;  // GLPK's primal status after the simplex, e.g. "GLP_FEAS"
  double max_violation = 0.0;  // of the point GLPK returns, recomputed here
};

LpFeasibility check_feasibility(const SparseQP& qp);

}  // namespace turboadmm::bench
