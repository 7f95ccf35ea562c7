#include "nonconvex_admm/anderson.hpp"

#include <Eigen/Cholesky>
#include <stdexcept>

namespace turboadmm::detail {

AndersonAccelerator::AndersonAccelerator(Eigen::Index size, int memory, double regularization)
    : memory_(memory),
      regularization_(regularization),
      size_(size),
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

void AndersonAccelerator::reset(Eigen::Index size) {
  if (size < 0 || size > g_.size()) throw std::invalid_argument("AndersonAccelerator::reset: size beyond storage");
  size_ = size;
  reset();
}

void AndersonAccelerator::propose(const Eigen::Ref<const Vector>& z, const Eigen::Ref<const Vector>& tz,
                                  Eigen::Ref<Vector> out) {
  const Eigen::Index n = size_;
  if (z.size() != n || tz.size() != n || out.size() != n)
    throw std::invalid_argument("AndersonAccelerator::propose: vectors of the wrong size");
  auto g = g_.head(n), g_prev = g_prev_.head(n), tz_prev = tz_prev_.head(n);
  auto dG = dG_.topRows(n), dF = dF_.topRows(n);
  g = tz - z;
  if (has_previous_ && memory_ > 0) {
    const int s = next_;
    dG.col(s) = g - g_prev;
    dF.col(s) = tz - tz_prev;
    next_ = (next_ + 1) % memory_;
    columns_ = std::min(columns_ + 1, memory_);
    for (int j = 0; j < columns_; ++j) gram_(s, j) = gram_(j, s) = dG.col(s).dot(dG.col(j));
  }
  g_prev = g;
  tz_prev = tz;
  has_previous_ = true;
  if (columns_ == 0) {
    if (out.data() != tz.data()) out = tz;
    return;
  }
  const int m = columns_;
  auto A = system_.topLeftCorner(m, m);
  A = gram_.topLeftCorner(m, m);
  A.diagonal().array() += regularization_ * A.trace() + 1e-300;
  rhs_.head(m).noalias() = dG.leftCols(m).transpose() * g;
  gamma_.head(m) = A.ldlt().solve(rhs_.head(m));
  if (out.data() != tz.data()) out = tz;
  out.noalias() -= dF.leftCols(m) * gamma_.head(m);
}

}  // namespace turboadmm::detail
