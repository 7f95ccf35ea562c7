#include "nonconvex_admm/anderson.hpp"

#include <cmath>
#include <stdexcept>

namespace turboadmm::detail {

namespace {

// A ← its Cholesky factor L (lower), then b ← A⁻¹ b; false when A is not positive definite.
template <class Block, class Rhs>
bool cholesky_solve_in_place(Block& A, Rhs& b) {
  const Eigen::Index m = A.rows();
  for (Eigen::Index j = 0; j < m; ++j) {
    double d = A(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= A(j, k) * A(j, k);
    if (!(d > 0.0)) return false;
    A(j, j) = std::sqrt(d);
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double v = A(i, j);
      for (Eigen::Index k = 0; k < j; ++k) v -= A(i, k) * A(j, k);
      A(i, j) = v / A(j, j);
    }
  }
  for (Eigen::Index i = 0; i < m; ++i) {  // L y = b
    for (Eigen::Index k = 0; k < i; ++k) b[i] -= A(i, k) * b[k];
    b[i] /= A(i, i);
  }
  for (Eigen::Index i = m - 1; i >= 0; --i) {  // Lᵀ x = y
    for (Eigen::Index k = i + 1; k < m; ++k) b[i] -= A(k, i) * b[k];
    b[i] /= A(i, i);
  }
  return true;
}

}  // namespace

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
  // γ by an in-place Cholesky of the small system: Eigen's ldlt() would allocate.
  auto gamma = gamma_.head(m);
  gamma = rhs_.head(m);
  if (!cholesky_solve_in_place(A, gamma)) gamma.setZero();  // degenerate history: the plain step
  if (out.data() != tz.data()) out = tz;
  out.noalias() -= dF.leftCols(m) * gamma_.head(m);
}

}  // namespace turboadmm::detail
