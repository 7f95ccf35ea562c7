#include "nonconvex_admm/anderson.hpp"

#include "common/vector_kernels.hpp"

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

// The long-vector passes as one sweep each (common/vector_kernels.hpp): the state has thousands
// of entries and every stream is read once per step; the first kSweptColumns columns (the
// memory is 5 by default) in the sweep, any further ones by Eigen afterwards.
void AndersonAccelerator::absorb(Eigen::Index offset, Eigen::Index length, const double* z, const double* tz,
                                 double* partial) {
  using kernels::kSweptColumns;
  const int m = memory_, s = slot_, cols = s >= 0 ? columns_after_ : 0, swept = std::min(cols, kSweptColumns);
  kernels::AbsorbStreams streams{length, z, tz, g_prev_.data() + offset, tz_prev_.data() + offset, nullptr, nullptr, {}};
  if (s >= 0) {
    streams.dg = dG_.col(s).data() + offset;
    streams.df = dF_.col(s).data() + offset;
  }
  for (int j = 0; j < swept; ++j) streams.cols[j] = dG_.col(j).data() + offset;
  double sums[kSweptColumns + 2];
  kernels::active().absorb(streams, swept, sums);
  partial[0] = sums[0];
  if (s < 0) return;
  for (int j = 0; j < swept; ++j) partial[1 + j] = sums[1 + j];
  partial[1 + m] = sums[1 + swept];  // Δgᵀ g_prev: with the row above, ΔGᵀ g without reading ΔG again
  const auto dg = dG_.col(s).segment(offset, length);
  for (int j = swept; j < cols; ++j) partial[1 + j] = dg.dot(dG_.col(j).segment(offset, length));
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
  using kernels::kSweptColumns;
  const int swept = std::min(columns_, kSweptColumns);
  const double* cols[kSweptColumns] = {};
  for (int j = 0; j < swept; ++j) cols[j] = dF_.col(j).data() + offset;
  kernels::active().propose(length, swept, cols, gamma_.data(), tz, out);
  if (columns_ > swept) {
    Eigen::Map<Vector> out_segment(out, length);
    out_segment.noalias() -=
        dF_.middleRows(offset, length).middleCols(swept, columns_ - swept) * gamma_.segment(swept, columns_ - swept);
  }
}

}  // namespace turboadmm::detail
