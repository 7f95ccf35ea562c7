#pragma once
// Independent optimality check of a centralized QP solution, used by tests and
// benchmarks to verify what a solver reports.
//
// Multiplier convention (as OSQP): Lagrangian ½zᵀPz + qᵀz + yᵀAz + y_boundᵀz, with
// y_k > 0 only where the upper bound is active and y_k < 0 only where the lower one is.

#include "turboadmm/backends/centralized/centralized_qp.hpp"

namespace turboadmm {

struct KktResiduals {
  double primal = 0.0;           // max violation of row and variable bounds
  double dual = 0.0;             // ‖P z + q + Aᵀ y + y_bound‖∞
  double complementarity = 0.0;  // max |y_k|·(distance of the constraint to the bound y_k pushes on)
  double sign = 0.0;             // max multiplier that pushes on an infinite bound
};

KktResiduals kkt_residuals(const SparseQP& qp, const Vector& z, const Vector& row_duals,
                           const Vector& bound_duals);

}  // namespace turboadmm
