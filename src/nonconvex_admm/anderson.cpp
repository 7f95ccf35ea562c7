#include "nonconvex_admm/anderson.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <type_traits>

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

// The long-vector passes as one sweep each (a state of thousands of entries, every iteration):
// absorb's eleven Eigen passes (differences, m + 1 dot products, copies) and propose's copy and
// product read every stream once instead. Lanes of GCC/Clang vector extensions, as wide as the
// build's registers (two doubles on a portable x86-64 build, four with AVX); the first kSweptColumns columns
// (Anderson's memory is 5 by default) in the sweep with their count fixed at compile time, any
// further ones by Eigen afterwards. Sums run per lane, then across lanes: a fixed order, so the
// result depends only on the segment, never on the thread that takes it.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"  // the lane type never crosses a library boundary
#endif
#if defined(__AVX__)
constexpr int kLaneWidth = 4;
#else
constexpr int kLaneWidth = 2;
#endif
using Lane = double __attribute__((vector_size(kLaneWidth * sizeof(double))));
constexpr int kSweptColumns = 8;

inline Lane load(const double* p) {
  Lane v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(double* p, Lane v) { std::memcpy(p, &v, sizeof v); }
inline double lane_sum(Lane v) {
  double sum = 0.0;
  for (int k = 0; k < kLaneWidth; ++k) sum += v[k];
  return sum;
}

struct AbsorbStreams {
  Eigen::Index length;
  const double *z, *tz;
  double *g, *tz_prev;  // g_prev in, g out; T z of the last step in, this step's out
  double *dg, *df;      // the new difference columns (nullptr: no column this step)
  const double* cols[kSweptColumns];  // the difference columns to dot with Δg (the new one among them)
};

// sums[0] = ‖g‖²; with a new column also sums[1 + j] = Δgᵀ ΔG_j (j < C), sums[1 + C] = Δgᵀ g_prev.
template <int C>
void absorb_sweep(const AbsorbStreams& a, double* sums) {
  const bool new_column = a.dg != nullptr;
  Lane acc[C + 1] = {}, gg = {}, dgg = {};
  double tail[C + 1] = {}, gg_tail = 0.0, dgg_tail = 0.0;
  const double* cols[C + 1] = {};  // local: stores through the other streams cannot move them
  for (int j = 0; j < C; ++j) cols[j] = a.cols[j];
  const double *z = a.z, *tzs = a.tz;
  double *g = a.g, *tz_prev = a.tz_prev, *dgs = a.dg, *df = a.df;
  const Eigen::Index n = a.length, vector_end = n - n % kLaneWidth;
  for (Eigen::Index i = 0; i < vector_end; i += kLaneWidth) {
    const Lane tz = load(tzs + i), g_new = tz - load(z + i), g_old = load(g + i);
    if (new_column) {
      const Lane dg = g_new - g_old;
      store(dgs + i, dg);
      store(df + i, tz - load(tz_prev + i));
      for (int j = 0; j < C; ++j) acc[j] += dg * load(cols[j] + i);
      dgg += dg * g_old;
    }
    gg += g_new * g_new;
    store(g + i, g_new);
    store(tz_prev + i, tz);
  }
  for (Eigen::Index i = vector_end; i < n; ++i) {
    const double tz = tzs[i], g_new = tz - z[i], g_old = g[i];
    if (new_column) {
      const double dg = g_new - g_old;
      dgs[i] = dg;
      df[i] = tz - tz_prev[i];
      for (int j = 0; j < C; ++j) tail[j] += dg * cols[j][i];
      dgg_tail += dg * g_old;
    }
    gg_tail += g_new * g_new;
    g[i] = g_new;
    tz_prev[i] = tz;
  }
  sums[0] = lane_sum(gg) + gg_tail;
  for (int j = 0; j < C; ++j) sums[1 + j] = lane_sum(acc[j]) + tail[j];
  sums[1 + C] = lane_sum(dgg) + dgg_tail;
}

// out = tz − Σ_{j<C} γ_j ΔF_j; out may alias tz (each entry is read before it is written).
template <int C>
void propose_sweep(Eigen::Index n, const double* const* columns, const double* weights, const double* tz, double* out) {
  const double* cols[C + 1] = {};  // local copies: the stores into out cannot move them
  double gamma[C + 1] = {};
  Lane gamma_lane[C + 1] = {};
  for (int j = 0; j < C; ++j) {
    cols[j] = columns[j];
    gamma[j] = weights[j];
    for (int k = 0; k < kLaneWidth; ++k) gamma_lane[j][k] = gamma[j];
  }
  const Eigen::Index vector_end = n - n % kLaneWidth;
  for (Eigen::Index i = 0; i < vector_end; i += kLaneWidth) {
    Lane v = load(tz + i);
    for (int j = 0; j < C; ++j) v -= gamma_lane[j] * load(cols[j] + i);
    store(out + i, v);
  }
  for (Eigen::Index i = vector_end; i < n; ++i) {
    double v = tz[i];
    for (int j = 0; j < C; ++j) v -= gamma[j] * cols[j][i];
    out[i] = v;
  }
}

// f(std::integral_constant<int, C>) for C = cols in 0..kSweptColumns.
template <class F>
void with_swept_columns(int cols, F&& f) {
  switch (cols) {
    case 0: f(std::integral_constant<int, 0>{}); return;
    case 1: f(std::integral_constant<int, 1>{}); return;
    case 2: f(std::integral_constant<int, 2>{}); return;
    case 3: f(std::integral_constant<int, 3>{}); return;
    case 4: f(std::integral_constant<int, 4>{}); return;
    case 5: f(std::integral_constant<int, 5>{}); return;
    case 6: f(std::integral_constant<int, 6>{}); return;
    case 7: f(std::integral_constant<int, 7>{}); return;
    default: f(std::integral_constant<int, kSweptColumns>{}); return;
  }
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
  const int m = memory_, s = slot_, cols = s >= 0 ? columns_after_ : 0, swept = std::min(cols, kSweptColumns);
  AbsorbStreams streams{length, z, tz, g_prev_.data() + offset, tz_prev_.data() + offset, nullptr, nullptr, {}};
  if (s >= 0) {
    streams.dg = dG_.col(s).data() + offset;
    streams.df = dF_.col(s).data() + offset;
  }
  for (int j = 0; j < swept; ++j) streams.cols[j] = dG_.col(j).data() + offset;
  double sums[kSweptColumns + 2];
  with_swept_columns(swept, [&](auto c) { absorb_sweep<decltype(c)::value>(streams, sums); });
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
  const int swept = std::min(columns_, kSweptColumns);
  const double* cols[kSweptColumns] = {};
  for (int j = 0; j < swept; ++j) cols[j] = dF_.col(j).data() + offset;
  with_swept_columns(swept, [&](auto c) { propose_sweep<decltype(c)::value>(length, cols, gamma_.data(), tz, out); });
  if (columns_ > swept) {
    Eigen::Map<Vector> out_segment(out, length);
    out_segment.noalias() -=
        dF_.middleRows(offset, length).middleCols(swept, columns_ - swept) * gamma_.segment(swept, columns_ - swept);
  }
}

}  // namespace turboadmm::detail
