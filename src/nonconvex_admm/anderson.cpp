#include "nonconvex_admm/anderson.hpp"

#include <Eigen/Cholesky>

namespace turboadmm::detail {

AndersonAccelerator::AndersonAccelerator(Eigen::Index size, int memory, double regularization)
    : memory_(memory),
      regularization_(regularization),
      dG_(size, memory),
      dF_(size, memory),
      gram_(memory, memory),
      g_prev_(size),
      tz_prev_(size),
      g_(size),
      rhs_(memory),
      gamma_(memory),
      system_(memory, memory) {}

void AndersonAccelerator::reset() {
  has_previous_ = false;
  columns_ = next_ = 0;
}

void AndersonAccelerator::propose(const Eigen::Ref<const Vector>& z, const Eigen::Ref<const Vector>& tz,
                                  Eigen::Ref<Vector> out) {
  g_ = tz - z;
  if (has_previous_ && memory_ > 0) {
    const int s = next_;
    dG_.col(s) = g_ - g_prev_;
    dF_.col(s) = tz - tz_prev_;
    next_ = (next_ + 1) % memory_;
    columns_ = std::min(columns_ + 1, memory_);
    for (int j = 0; j < columns_; ++j) gram_(s, j) = gram_(j, s) = dG_.col(s).dot(dG_.col(j));
  }
  g_prev_ = g_;
  tz_prev_ = tz;
  has_previous_ = true;
  if (columns_ == 0) {
    if (out.data() != tz.data()) out = tz;
    return;
  }
  const int m = columns_;
  auto A = system_.topLeftCorner(m, m);
  A = gram_.topLeftCorner(m, m);
  A.diagonal().array() += regularization_ * A.trace() + 1e-300;
  rhs_.head(m).noalias() = dG_.leftCols(m).transpose() * g_;
  gamma_.head(m) = A.ldlt().solve(rhs_.head(m));
  if (out.data() != tz.data()) out = tz;
  out.noalias() -= dF_.leftCols(m) * gamma_.head(m);
}

}  // namespace turboadmm::detail
