#include "nonconvex_admm/anderson.hpp"

#include <algorithm>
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

AndersonAccelerator::AndersonAccelerator(Eigen::Index capacity, int memory, double regularization)
    : memory_(memory),
      regularization_(regularization),
      size_(capacity),
      dG_(capacity, memory),
      dF_(capacity, memory),
      g_prev_(capacity),
      tz_prev_(capacity),
      gram_(memory, memory),
      dGtg_(memory),
      gamma_(memory),
      system_(memory, memory) {}

void AndersonAccelerator::reset() {
  has_previous_ = absorbing_ = false;
  columns_ = next_ = 0;
  slot_ = -1;  // a commit() of the step absorbed before the reset starts the history afresh
  columns_after_ = 0;
}

void AndersonAccelerator::reset(Eigen::Index size) {
  if (size < 0 || size > g_prev_.size()) throw std::invalid_argument("AndersonAccelerator::reset: size beyond storage");
  size_ = size;
  reset();
}

void AndersonAccelerator::begin_step() {
  if (absorbing_) reset();
  absorbing_ = true;
  const bool adds_column = has_previous_ && memory_ > 0;
  slot_ = adds_column ? next_ : -1;
  columns_after_ = adds_column ? std::min(columns_ + 1, memory_) : columns_;
}

void AndersonAccelerator::absorb(Eigen::Index offset, Eigen::Index length, const double* z, const double* tz,
                                 double* partial) {
  const int m = memory_, cols = columns_after_, s = slot_;
  const Eigen::Map<const Vector> Z(z, length), TZ(tz, length);
  // g = T z − z goes straight into g_prev_'s segment (after the new ΔG column read the old one):
  // one stream fewer through a state that does not fit in cache.
  auto g = g_prev_.segment(offset, length), tz_prev = tz_prev_.segment(offset, length);
  if (s >= 0) {
    auto dg = dG_.col(s).segment(offset, length);
    dg = (TZ - Z) - g;
    dF_.col(s).segment(offset, length) = TZ - tz_prev;
    for (int j = 0; j < cols; ++j) partial[1 + j] = dg.dot(dG_.col(j).segment(offset, length));
    partial[1 + m] = dg.dot(g);  // Δgᵀ g_prev: with the row above, ΔGᵀ g without reading ΔG again
  }
  g = TZ - Z;
  partial[0] = g.squaredNorm();
  tz_prev = TZ;
}

double AndersonAccelerator::commit(const double* partial_sum) {
  absorbing_ = false;
  if (slot_ >= 0) {
    next_ = (next_ + 1) % memory_;
    for (int j = 0; j < columns_after_; ++j) gram_(slot_, j) = gram_(j, slot_) = partial_sum[1 + j];
    // ΔGᵀg from the last step's: g = g_prev + Δg, so ΔG_jᵀg = ΔG_jᵀg_prev + (row of the Gram
    // matrix); the new column's own from Δgᵀg_prev. Each column sees at most m such updates.
    for (int j = 0; j < columns_after_; ++j)
      dGtg_[j] = (j == slot_ ? partial_sum[1 + memory_] : dGtg_[j]) + gram_(slot_, j);
  }
  columns_ = columns_after_;
  has_previous_ = true;
  if (columns_ > 0) {
    const int m = columns_;
    auto A = system_.topLeftCorner(m, m);
    A = gram_.topLeftCorner(m, m);
    A.diagonal().array() += regularization_ * A.trace() + 1e-300;
    // γ by an in-place Cholesky of the small system: Eigen's ldlt() would allocate.
    auto gamma = gamma_.head(m);
    gamma = dGtg_.head(m);
    if (!cholesky_solve_in_place(A, gamma)) gamma.setZero();  // degenerate history: the plain step
  }
  return std::sqrt(partial_sum[0]);
}

void AndersonAccelerator::propose(Eigen::Index offset, Eigen::Index length, const double* tz, double* out) const {
  Eigen::Map<Vector> out_segment(out, length);
  if (out != tz) out_segment = Eigen::Map<const Vector>(tz, length);
  if (columns_ > 0)
    out_segment.noalias() -= dF_.middleRows(offset, length).leftCols(columns_) * gamma_.head(columns_);
}

}  // namespace turboadmm::detail
