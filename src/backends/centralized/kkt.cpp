#include "turboadmm/backends/centralized/kkt.hpp"

#include <algorithm>
#include <cmath>

namespace turboadmm {

namespace {

// Folds one constraint lo ≤ value ≤ hi with multiplier y into the residuals.
void check_constraint(double value, double lo, double hi, double y, KktResiduals& r) {
  r.primal = std::max({r.primal, lo - value, value - hi});
  if (y > 0.0) {
    if (std::isinf(hi)) r.sign = std::max(r.sign, y);
    else r.complementarity = std::max(r.complementarity, y * std::abs(hi - value));
  } else if (y < 0.0) {
    if (std::isinf(lo)) r.sign = std::max(r.sign, -y);
    else r.complementarity = std::max(r.complementarity, -y * std::abs(value - lo));
  }
}

}  // namespace

KktResiduals kkt_residuals(const SparseQP& qp, const Vector& z, const Vector& row_duals,
                           const Vector& bound_duals) {
  KktResiduals r;
  const Vector Az = qp.A * z;
  for (int k = 0; k < qp.num_rows(); ++k)
    check_constraint(Az(k), qp.row_lower(k), qp.row_upper(k), row_duals(k), r);
  for (int k = 0; k < qp.num_variables(); ++k)
    check_constraint(z(k), qp.var_lower(k), qp.var_upper(k), bound_duals(k), r);
  const Vector stationarity = qp.P * z + qp.q + qp.A.transpose() * row_duals + bound_duals;
  r.dual = stationarity.size() ? stationarity.cwiseAbs().maxCoeff() : 0.0;
  return r;
}

}  // namespace turboadmm
