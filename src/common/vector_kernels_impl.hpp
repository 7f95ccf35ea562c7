#pragma once
// The kernels of vector_kernels.hpp for lanes of W doubles (GCC/Clang vector extensions),
// included by exactly two translation units: the portable one and the AVX2 one, each of which
// defines its set in an anonymous namespace (internal linkage: the AVX2 code can never be
// picked by the linker for the portable one). Plain C++ only here: no library headers whose
// inline functions the AVX2 unit would emit with AVX2 instructions.

#include <cstring>

#include "common/vector_kernels.hpp"

namespace turboadmm::detail::kernels {
namespace {

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"  // lane types never cross a translation unit
#endif

// The lane types spelled out: GCC drops vector_size with a template-dependent size.
template <int W>
struct LaneType;
template <>
struct LaneType<2> {
  typedef double type __attribute__((vector_size(16)));
};
template <>
struct LaneType<4> {
  typedef double type __attribute__((vector_size(32)));
};

template <int W>
struct Lanes {
  using Lane = typename LaneType<W>::type;
  static Lane load(const double* p) {
    Lane v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  static void store(double* p, Lane v) { std::memcpy(p, &v, sizeof v); }
  static Lane splat(double x) {
    Lane v;
    for (int k = 0; k < W; ++k) v[k] = x;
    return v;
  }
  static double sum(Lane v) {
    double s = 0.0;
    for (int k = 0; k < W; ++k) s += v[k];
    return s;
  }
};

// y (+)= A x (the AVX2 set's; the portable set uses Eigen's, as fast there): blocks of kLanes lanes of rows over all columns (the block's accumulators stay in
// registers, x_j is broadcast once per block), then single lanes, then scalar rows.
template <int W>
void matvec(long rows, long cols, const double* A, long lda, const double* x, double* y, bool accumulate) {
  using L = Lanes<W>;
  using Lane = typename L::Lane;
  constexpr int kLanes = 5;  // 5 accumulators of 4 doubles: 20 rows, a T = 20 agent's inputs in two blocks
  constexpr int kBlock = kLanes * W;
  long i = 0;
  for (; i + kBlock <= rows; i += kBlock) {
    Lane acc[kLanes];
    for (int b = 0; b < kLanes; ++b) acc[b] = accumulate ? L::load(y + i + b * W) : Lane{};
    for (long j = 0; j < cols; ++j) {
      const Lane xj = L::splat(x[j]);
      const double* a = A + j * lda + i;
      for (int b = 0; b < kLanes; ++b) acc[b] += L::load(a + b * W) * xj;
    }
    for (int b = 0; b < kLanes; ++b) L::store(y + i + b * W, acc[b]);
  }
  for (; i + W <= rows; i += W) {
    Lane acc = accumulate ? L::load(y + i) : Lane{};
    for (long j = 0; j < cols; ++j) acc += L::load(A + j * lda + i) * L::splat(x[j]);
    L::store(y + i, acc);
  }
  for (; i < rows; ++i) {
    double acc = accumulate ? y[i] : 0.0;
    for (long j = 0; j < cols; ++j) acc += A[j * lda + i] * x[j];
    y[i] = acc;
  }
}

template <int W, int C>
void absorb_sweep(const AbsorbStreams& a, double* sums) {
  using L = Lanes<W>;
  using Lane = typename L::Lane;
  const bool new_column = a.dg != nullptr;
  Lane acc[C + 1] = {}, gg = {}, dgg = {};
  double tail[C + 1] = {}, gg_tail = 0.0, dgg_tail = 0.0;
  const double* cols[C + 1] = {};  // local: stores through the other streams cannot move them
  for (int j = 0; j < C; ++j) cols[j] = a.cols[j];
  const double *z = a.z, *tzs = a.tz;
  double *g = a.g, *tz_prev = a.tz_prev, *dgs = a.dg, *df = a.df;
  const long n = a.length, vector_end = n - n % W;
  for (long i = 0; i < vector_end; i += W) {
    const Lane tz = L::load(tzs + i), g_new = tz - L::load(z + i), g_old = L::load(g + i);
    if (new_column) {
      const Lane dg = g_new - g_old;
      L::store(dgs + i, dg);
      L::store(df + i, tz - L::load(tz_prev + i));
      for (int j = 0; j < C; ++j) acc[j] += dg * L::load(cols[j] + i);
      dgg += dg * g_old;
    }
    gg += g_new * g_new;
    L::store(g + i, g_new);
    L::store(tz_prev + i, tz);
  }
  for (long i = vector_end; i < n; ++i) {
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
  sums[0] = L::sum(gg) + gg_tail;
  for (int j = 0; j < C; ++j) sums[1 + j] = L::sum(acc[j]) + tail[j];
  sums[1 + C] = L::sum(dgg) + dgg_tail;
}

template <int W, int C>
void propose_sweep(long n, const double* const* columns, const double* weights, const double* tz, double* out) {
  using L = Lanes<W>;
  using Lane = typename L::Lane;
  const double* cols[C + 1] = {};  // local copies: the stores into out cannot move them
  double gamma[C + 1] = {};
  Lane gamma_lane[C + 1] = {};
  for (int j = 0; j < C; ++j) {
    cols[j] = columns[j];
    gamma[j] = weights[j];
    gamma_lane[j] = L::splat(gamma[j]);
  }
  const long vector_end = n - n % W;
  for (long i = 0; i < vector_end; i += W) {
    Lane v = L::load(tz + i);
    for (int j = 0; j < C; ++j) v -= gamma_lane[j] * L::load(cols[j] + i);
    L::store(out + i, v);
  }
  for (long i = vector_end; i < n; ++i) {
    double v = tz[i];
    for (int j = 0; j < C; ++j) v -= gamma[j] * cols[j][i];
    out[i] = v;
  }
}

// One state in one lane of four doubles: A's columns and B's stay in registers, x_t's entries are
// broadcast; B u_t (independent of x_t) and the two halves of A x_t are separate chains, so a
// step waits on two multiply-adds instead of six. The box test is one mask ORed over the steps
// and read once at the end (every state is written either way).
inline bool roll_out_4x2(int T, const double* A, const double* B, const double* x0, const double* lo,
                         const double* hi, const double* u, double* x, bool check) {
  using L = Lanes<4>;
  using Lane = L::Lane;
  using Mask = decltype(Lane{} < Lane{});
  const Lane a0 = L::load(A), a1 = L::load(A + 4), a2 = L::load(A + 8), a3 = L::load(A + 12);
  const Lane b0 = L::load(B), b1 = L::load(B + 4), low = L::load(lo), high = L::load(hi);
  Lane xt = L::load(x0);
  L::store(x, xt);
  Mask outside = {};
  for (int t = 0; t < T; ++t) {
    const Lane bu = b0 * u[2 * t] + b1 * u[2 * t + 1];  // scalar operands: broadcast
    xt = (a0 * xt[0] + a1 * xt[1]) + (a2 * xt[2] + a3 * xt[3] + bu);
    L::store(x + 4 * (t + 1), xt);
    outside |= (xt > high) | (xt < low);
  }
  return !check || (outside[0] | outside[1] | outside[2] | outside[3]) == 0;
}

// The 2-D half-space pair step, W/2 steps per lane group (W = 2: one step, the portable set's;
// W = 4: two, an odd last step of a run on two-double lanes), branch-free: where a copy already
// satisfies its half-space the move is 0. Each lane's gap n·(v_a − v_b) is its step's two
// products added (the same sum in both lanes of a step). The record blocks are plain stores:
// a run's arrays are contiguous. The maxima stay in lanes across the runs.
// Without multiply-add contraction: the step is then operation for operation the scalar one
// of consensus.cpp (the 3-D and exact paths), so 2-D and embedded 3-D runs agree bitwise in
// either kernel set.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=off")
#endif
template <int W>
struct PairStepper {
  using L = Lanes<W>;
  using Lane = typename L::Lane;
  using Bits = decltype(Lane{} < Lane{});
  const double *n, *pi, *pj;  // locals: stores through a, b, … cannot move them
  double *a, *b, *ya, *yb;
  Lane al, bl, d, mm;
  Lane primal{}, change{}, position{}, dual{}, shortfall{};
  explicit PairStepper(const PairArrays& p)
      : n(p.n), pi(p.pi), pj(p.pj), a(p.a), b(p.b), ya(p.ya), yb(p.yb), al(L::splat(p.alpha)),
        bl(L::splat(1.0 - p.alpha)), d(L::splat(p.d)), mm(L::splat(p.max_move)) {}
  static Lane abs(Lane v) {
    const Bits magnitude = ~(Bits{} + (static_cast<long long>(1) << 63));  // every bit but the sign
    return reinterpret_cast<Lane>(reinterpret_cast<Bits>(v) & magnitude);
  }
  static Lane max(Lane x, Lane y) { return x > y ? x : y; }
  // Entries [o, o + W) of the arrays; the record blocks (len entries each) at before/after + r.
  template <bool kRelative>
  void step(long o, double* before, double* after, long r, long len) {
#if defined(__clang__)
#pragma clang fp contract(off)
#endif
    const Lane A = L::load(a + o), B = L::load(b + o), YA = L::load(ya + o), YB = L::load(yb + o);
    const Lane PI = L::load(pi + o), PJ = L::load(pj + o), N = L::load(n + o);
    if (before != nullptr) {
      L::store(before + r, A), L::store(before + len + r, B);
      L::store(before + 2 * len + r, YA), L::store(before + 3 * len + r, YB);
    }
    const Lane HA = al * PI + bl * A, HB = al * PJ + bl * B;  // over-relaxed C x
    Lane VA = HA + YA, VB = HB + YB;
    const Lane D = N * (VA - VB);
    Lane swapped;  // each step's two products in swapped order
    for (int k = 0; k < W; ++k) swapped[k] = D[k ^ 1];
    const Lane gap = D + swapped;
    const Lane wanted = 0.5 * (d - gap), clipped = wanted < mm ? wanted : mm;
    const Lane half = gap < d ? clipped : Lane{};
    const Lane move = half * N;
    VA += move;
    VB -= move;
    shortfall = max(shortfall, d - gap - 2.0 * half);
    const Lane NYA = YA + (HA - VA), NYB = YB + (HB - VB);
    change = max(change, max(abs(VA - A), abs(VB - B)));
    primal = max(primal, max(abs(PI - VA), abs(PJ - VB)));
    if (kRelative) {
      position = max(position, max(max(abs(PI), abs(PJ)), max(abs(VA), abs(VB))));
      dual = max(dual, max(abs(NYA), abs(NYB)));
    }
    L::store(a + o, VA), L::store(b + o, VB), L::store(ya + o, NYA), L::store(yb + o, NYB);
    if (after != nullptr) {
      L::store(after + r, VA), L::store(after + len + r, VB);
      L::store(after + 2 * len + r, NYA), L::store(after + 3 * len + r, NYB);
    }
  }
  void into(PairMaxima& out) const {
    for (int k = 0; k < W; ++k) {
      out.primal = out.primal > primal[k] ? out.primal : primal[k];
      out.change = out.change > change[k] ? out.change : change[k];
      out.position = out.position > position[k] ? out.position : position[k];
      out.dual = out.dual > dual[k] ? out.dual : dual[k];
      out.shortfall = out.shortfall > shortfall[k] ? out.shortfall : shortfall[k];
    }
  }
};

template <int W, bool kRelative>
void pair_step_2d_runs(const PairArrays& p, const StepRun* runs, int run_count, PairMaxima& out) {
  PairStepper<W> wide(p);
  PairStepper<2> narrow(p);  // odd last steps (W = 4)
  double *before = p.before, *after = p.after;
  for (int k = 0; k < run_count; ++k) {
    const long o = 2L * runs[k].first, len = 2L * runs[k].count, paired = W == 4 ? len - len % 4 : len;
    for (long r = 0; r < paired; r += W) wide.template step<kRelative>(o + r, before, after, r, len);
    if (paired < len) narrow.template step<kRelative>(o + paired, before, after, paired, len);
    if (before != nullptr) before += 4 * len;
    if (after != nullptr) after += 4 * len;
  }
  wide.into(out);
  if (W == 4) narrow.into(out);
}

template <int W>
void pair_step_2d(const PairArrays& p, const StepRun* runs, int run_count, bool relative, PairMaxima& out) {
  if (relative)
    pair_step_2d_runs<W, true>(p, runs, run_count, out);
  else
    pair_step_2d_runs<W, false>(p, runs, run_count, out);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC pop_options
#endif

// Lanes of W compared at once, one mask ORed over them (read once at the end).
template <int W>
bool within(long n, const double* v, const double* lo, const double* hi) {
  using L = Lanes<W>;
  using Lane = typename L::Lane;
  using Bits = decltype(Lane{} < Lane{});
  Bits outside{};
  long i = 0;
  for (; i + W <= n; i += W) {
    const Lane x = L::load(v + i);
    outside |= ~((x >= L::load(lo + i)) & (x <= L::load(hi + i)));  // NaN: both false
  }
  bool ok = true;
  for (int k = 0; k < W; ++k) ok &= outside[k] == 0;
  for (; i < n; ++i) ok &= (v[i] >= lo[i]) & (v[i] <= hi[i]);
  return ok;
}

// Right-looking Cholesky (each update an axpy down a column), then L⁻¹ column by column (L m = e_j
// from row j on): loops the compiler vectorizes at the set's width (restrict: the columns of L
// and M never overlap).
inline bool inverse_cholesky_factor(long n, double* L, double* M) {
  for (long k = 0; k < n; ++k) {
    double* __restrict lk = L + k * n;
    if (!(lk[k] > 0.0)) return false;
    const double d = __builtin_sqrt(lk[k]);
    lk[k] = d;
    const double inv = 1.0 / d;
    for (long i = k + 1; i < n; ++i) lk[i] *= inv;
    for (long j = k + 1; j < n; ++j) {
      double* __restrict lj = L + j * n;
      const double ljk = lk[j];
      for (long i = j; i < n; ++i) lj[i] -= lk[i] * ljk;
    }
  }
  for (long j = 0; j < n; ++j) {
    double* __restrict m = M + j * n;
    for (long i = 0; i < n; ++i) m[i] = i == j ? 1.0 : 0.0;
    for (long k = j; k < n; ++k) {
      const double* __restrict lk = L + k * n;
      m[k] /= lk[k];
      const double mk = m[k];
      for (long i = k + 1; i < n; ++i) m[i] -= mk * lk[i];
    }
  }
  return true;
}

// The sweeps' column count as a compile-time constant.
template <int W>
void absorb(const AbsorbStreams& a, int columns, double* sums) {
  switch (columns) {
    case 0: return absorb_sweep<W, 0>(a, sums);
    case 1: return absorb_sweep<W, 1>(a, sums);
    case 2: return absorb_sweep<W, 2>(a, sums);
    case 3: return absorb_sweep<W, 3>(a, sums);
    case 4: return absorb_sweep<W, 4>(a, sums);
    case 5: return absorb_sweep<W, 5>(a, sums);
    case 6: return absorb_sweep<W, 6>(a, sums);
    case 7: return absorb_sweep<W, 7>(a, sums);
    default: return absorb_sweep<W, kSweptColumns>(a, sums);
  }
}
template <int W>
void propose(long n, int columns, const double* const* cols, const double* gamma, const double* tz, double* out) {
  switch (columns) {
    case 0: return propose_sweep<W, 0>(n, cols, gamma, tz, out);
    case 1: return propose_sweep<W, 1>(n, cols, gamma, tz, out);
    case 2: return propose_sweep<W, 2>(n, cols, gamma, tz, out);
    case 3: return propose_sweep<W, 3>(n, cols, gamma, tz, out);
    case 4: return propose_sweep<W, 4>(n, cols, gamma, tz, out);
    case 5: return propose_sweep<W, 5>(n, cols, gamma, tz, out);
    case 6: return propose_sweep<W, 6>(n, cols, gamma, tz, out);
    case 7: return propose_sweep<W, 7>(n, cols, gamma, tz, out);
    default: return propose_sweep<W, kSweptColumns>(n, cols, gamma, tz, out);
  }
}

}  // namespace
}  // namespace turboadmm::detail::kernels
