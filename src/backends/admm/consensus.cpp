#include "turboadmm/backends/admm/consensus.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

#if defined(__GNUC__)
#define TURBOADMM_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define TURBOADMM_ALWAYS_INLINE inline
#endif

// The pair set's (clipped) projection of one copy (va, vb) in place, on raw arrays of dp entries
// (dp fixed at compile time where it is not 0): no temporaries, so the pair phase never
// allocates. Returns the copy's shortfall d − nᵀ(a − b) (half-space) or d − ‖a − b‖ (exact).
// The half-space projection keeps the midpoint and moves a and b apart along ±n (the set's
// normal in (a, b) space is (n, −n), of squared norm 2); the exact one keeps the midpoint and
// pushes them apart along their difference (along n when they coincide: no direction of their own).
// Inlined into the pair step: as a call, its arrays (the step's locals) would go through memory.
template <int DP>
TURBOADMM_ALWAYS_INLINE double project_copy(int dp_runtime, const double* n, double d, PairProjection mode,
                                            double max_move, double* va, double* vb) {
  const int dp = DP > 0 ? DP : dp_runtime;
  if (mode == PairProjection::HalfSpace) {
    double gap = 0.0;
    for (int k = 0; k < dp; ++k) gap += n[k] * (va[k] - vb[k]);
    if (gap >= d) return d - gap;
    const double half = std::min(0.5 * (d - gap), max_move);
    for (int k = 0; k < dp; ++k) va[k] += half * n[k], vb[k] -= half * n[k];
    return d - gap - 2.0 * half;
  }
  double dist2 = 0.0;
  for (int k = 0; k < dp; ++k) dist2 += (va[k] - vb[k]) * (va[k] - vb[k]);
  const double dist = std::sqrt(dist2);
  if (dist >= d) return d - dist;
  const bool coincident = dist <= 1e-12;
  const double half = std::min(0.5 * d, 0.5 * dist + max_move);
  for (int k = 0; k < dp; ++k) {
    const double mid = 0.5 * (va[k] + vb[k]), dir = coincident ? n[k] : (va[k] - vb[k]) / dist;
    va[k] = mid + half * dir;
    vb[k] = mid - half * dir;
  }
  return d - 2.0 * half;
}

}  // namespace

const char* to_string(PairProjection projection) {
  return projection == PairProjection::Exact ? "exact" : "half-space";
}

void project_half_space(const Eigen::Ref<const Vector>& n, double d, Eigen::Ref<Vector> a, Eigen::Ref<Vector> b,
                        double max_move) {
  project_copy<0>(static_cast<int>(n.size()), n.data(), d, PairProjection::HalfSpace, max_move, a.data(), b.data());
}

void project_exact(const Eigen::Ref<const Vector>& n, double d, Eigen::Ref<Vector> a, Eigen::Ref<Vector> b,
                   double max_move) {
  project_copy<0>(static_cast<int>(n.size()), n.data(), d, PairProjection::Exact, max_move, a.data(), b.data());
}

void PairConsensus::resize(int position_dim, int horizon) {
  for (Matrix* m : {&a, &b, &ya, &yb}) m->setZero(position_dim, horizon);
}

namespace {

void project(PairProjection mode, const Eigen::Ref<const Vector>& n, double d, Eigen::Ref<Vector> a,
             Eigen::Ref<Vector> b, double max_move) {
  if (mode == PairProjection::HalfSpace)
    project_half_space(n, d, a, b, max_move);
  else
    project_exact(n, d, a, b, max_move);
}

}  // namespace

void PairConsensus::reset(const Matrix& normals, const Matrix& pos_i, const Matrix& pos_j, double d,
                          PairProjection mode, double max_move) {
  a = pos_i;
  b = pos_j;
  ya.setZero();
  yb.setZero();
  shortfall = 0.0;
  for (int t = 0; t < a.cols(); ++t) {
    project(mode, normals.col(t), d, a.col(t), b.col(t), max_move);
    const double reached = mode == PairProjection::HalfSpace ? normals.col(t).dot(a.col(t) - b.col(t))
                                                             : (a.col(t) - b.col(t)).norm();
    shortfall = std::max(shortfall, d - reached);
  }
  primal = change = dual = 0.0;
  position = std::max({pos_i.lpNorm<Eigen::Infinity>(), pos_j.lpNorm<Eigen::Infinity>(),
                       a.lpNorm<Eigen::Infinity>(), b.lpNorm<Eigen::Infinity>()});
}

namespace {

// Positions are at most 3-D (validate() enforces it); the pair step keeps them on the stack.
constexpr int kMaxPositionDim = 3;

// The pair step on raw column-major d_p × T storage, d_p fixed at compile time for the usual
// 2D and 3D cases: this loop runs for every (pair, step) in every ADMM iteration. Each copy is
// read into locals, computed, and written back once: through the raw pointers (which could
// alias, for all the compiler knows) every store would otherwise force the next reads again.
// `record` (optional) receives each active copy's (a, b, y_a, y_b) before and after the step.
template <int DP, bool kRelative>
void update_columns(int dp_runtime, int T, const double* n, const double* pi, const double* pj, double d, double alpha,
                    PairProjection mode, double max_move, const unsigned char* active, double* a, double* b,
                    double* ya, double* yb, const PairConsensus::StepRecord* record, PairConsensus& out) {
  constexpr int kDim = DP > 0 ? DP : kMaxPositionDim;
  const int dp = DP > 0 ? DP : dp_runtime;
  double primal = 0.0, change = 0.0, position = 0.0, dual = 0.0, shortfall = 0.0;
  double* before = record != nullptr ? record->before : nullptr;
  double* after = record != nullptr ? record->after : nullptr;
  for (int t = 0; t < T; ++t) {
    if (active != nullptr && active[t] == 0) continue;  // a copy out of the consensus: stays 0
    const int o = t * dp;
    double A[kDim], B[kDim], YA[kDim], YB[kDim], PI[kDim], PJ[kDim], VA[kDim], VB[kDim], HA[kDim], HB[kDim];
    for (int k = 0; k < dp; ++k) {
      A[k] = a[o + k], B[k] = b[o + k], YA[k] = ya[o + k], YB[k] = yb[o + k];
      PI[k] = pi[o + k], PJ[k] = pj[o + k];
    }
    if (before != nullptr) {
      for (int k = 0; k < dp; ++k)
        before[k] = A[k], before[dp + k] = B[k], before[2 * dp + k] = YA[k], before[3 * dp + k] = YB[k];
      before += 4 * dp;
    }
    for (int k = 0; k < dp; ++k) {
      HA[k] = alpha * PI[k] + (1.0 - alpha) * A[k];  // over-relaxed C x
      HB[k] = alpha * PJ[k] + (1.0 - alpha) * B[k];
      VA[k] = HA[k] + YA[k];
      VB[k] = HB[k] + YB[k];
    }
    shortfall = std::max(shortfall, project_copy<DP>(dp, n + o, d, mode, max_move, VA, VB));
    for (int k = 0; k < dp; ++k) {
      YA[k] += HA[k] - VA[k];
      YB[k] += HB[k] - VB[k];
      change = std::max(change, std::max(std::abs(VA[k] - A[k]), std::abs(VB[k] - B[k])));
      primal = std::max(primal, std::max(std::abs(PI[k] - VA[k]), std::abs(PJ[k] - VB[k])));
      if (kRelative) {  // the next two only enter the eps_rel part of the tolerances
        position = std::max(position, std::max(std::max(std::abs(PI[k]), std::abs(PJ[k])),
                                               std::max(std::abs(VA[k]), std::abs(VB[k]))));
        dual = std::max(dual, std::max(std::abs(YA[k]), std::abs(YB[k])));
      }
      a[o + k] = VA[k], b[o + k] = VB[k], ya[o + k] = YA[k], yb[o + k] = YB[k];
    }
    if (after != nullptr) {
      for (int k = 0; k < dp; ++k)
        after[k] = VA[k], after[dp + k] = VB[k], after[2 * dp + k] = YA[k], after[3 * dp + k] = YB[k];
      after += 4 * dp;
    }
  }
  out.primal = primal;
  out.change = change;
  out.position = position;
  out.dual = dual;
  out.shortfall = shortfall;
}

#if defined(__SSE2__)
// The same step for 2-D positions and the half-space set, one SSE2 register per position:
// operation for operation the scalar one's (bitwise equal results: max is order-free, the gap's
// two products are added in the same order), a third of its instructions.
template <bool kRelative>
void update_columns_2d_half_space(int T, const double* n, const double* pi, const double* pj, double d, double alpha,
                                  double max_move, const unsigned char* active, double* a, double* b, double* ya,
                                  double* yb, const PairConsensus::StepRecord* record, PairConsensus& out) {
  const __m128d al = _mm_set1_pd(alpha), bl = _mm_set1_pd(1.0 - alpha);
  const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  const auto abs = [&](__m128d v) { return _mm_and_pd(v, abs_mask); };
  __m128d primal = _mm_setzero_pd(), change = primal, position = primal, dual = primal;
  double shortfall = 0.0;
  double* before = record != nullptr ? record->before : nullptr;
  double* after = record != nullptr ? record->after : nullptr;
  for (int t = 0; t < T; ++t) {
    if (active != nullptr && active[t] == 0) continue;  // a copy out of the consensus: stays 0
    const int o = 2 * t;
    const __m128d A = _mm_loadu_pd(a + o), B = _mm_loadu_pd(b + o), YA = _mm_loadu_pd(ya + o),
                  YB = _mm_loadu_pd(yb + o), PI = _mm_loadu_pd(pi + o), PJ = _mm_loadu_pd(pj + o),
                  N = _mm_loadu_pd(n + o);
    if (before != nullptr) {
      _mm_storeu_pd(before, A), _mm_storeu_pd(before + 2, B), _mm_storeu_pd(before + 4, YA),
          _mm_storeu_pd(before + 6, YB);
      before += 8;
    }
    const __m128d HA = _mm_add_pd(_mm_mul_pd(al, PI), _mm_mul_pd(bl, A));  // over-relaxed C x
    const __m128d HB = _mm_add_pd(_mm_mul_pd(al, PJ), _mm_mul_pd(bl, B));
    __m128d VA = _mm_add_pd(HA, YA), VB = _mm_add_pd(HB, YB);
    const __m128d D = _mm_mul_pd(N, _mm_sub_pd(VA, VB));
    const double gap = _mm_cvtsd_f64(D) + _mm_cvtsd_f64(_mm_unpackhi_pd(D, D));
    double copy_shortfall = d - gap;
    if (gap < d) {
      const double half = std::min(0.5 * (d - gap), max_move);
      const __m128d move = _mm_mul_pd(_mm_set1_pd(half), N);
      VA = _mm_add_pd(VA, move);
      VB = _mm_sub_pd(VB, move);
      copy_shortfall = d - gap - 2.0 * half;
    }
    shortfall = std::max(shortfall, copy_shortfall);
    const __m128d NYA = _mm_add_pd(YA, _mm_sub_pd(HA, VA)), NYB = _mm_add_pd(YB, _mm_sub_pd(HB, VB));
    change = _mm_max_pd(_mm_max_pd(abs(_mm_sub_pd(VA, A)), abs(_mm_sub_pd(VB, B))), change);
    primal = _mm_max_pd(_mm_max_pd(abs(_mm_sub_pd(PI, VA)), abs(_mm_sub_pd(PJ, VB))), primal);
    if (kRelative) {  // only for the eps_rel part of the tolerances
      position = _mm_max_pd(_mm_max_pd(_mm_max_pd(abs(PI), abs(PJ)), _mm_max_pd(abs(VA), abs(VB))), position);
      dual = _mm_max_pd(_mm_max_pd(abs(NYA), abs(NYB)), dual);
    }
    _mm_storeu_pd(a + o, VA), _mm_storeu_pd(b + o, VB), _mm_storeu_pd(ya + o, NYA), _mm_storeu_pd(yb + o, NYB);
    if (after != nullptr) {
      _mm_storeu_pd(after, VA), _mm_storeu_pd(after + 2, VB), _mm_storeu_pd(after + 4, NYA),
          _mm_storeu_pd(after + 6, NYB);
      after += 8;
    }
  }
  const auto lanes_max = [](__m128d v) { return std::max(_mm_cvtsd_f64(v), _mm_cvtsd_f64(_mm_unpackhi_pd(v, v))); };
  out.primal = lanes_max(primal);
  out.change = lanes_max(change);
  out.position = lanes_max(position);
  out.dual = lanes_max(dual);
  out.shortfall = shortfall;
}
#endif

// Calls f(std::integral_constant<int, DP>) with DP = dp for 2-D and 3-D positions, 0 (runtime) else.
template <class F>
void with_position_dim(int dp, F&& f) {
  if (dp > kMaxPositionDim)  // PairConsensus is public: never trust that validate() ran
    throw InvalidInputError("pair.position_dim", std::to_string(dp) + " rows, at most 3 supported");
  if (dp == 2)
    f(std::integral_constant<int, 2>{});
  else if (dp == 3)
    f(std::integral_constant<int, 3>{});
  else
    f(std::integral_constant<int, 0>{});
}

}  // namespace

void PairConsensus::update(const Matrix& normals, const Matrix& pos_i, const Matrix& pos_j, double d, double alpha,
                           PairProjection mode, bool relative, double max_move, const unsigned char* active,
                           const StepRecord* record) {
  const int dp = static_cast<int>(a.rows()), T = static_cast<int>(a.cols());
#if defined(__SSE2__)
  if (dp == 2 && mode == PairProjection::HalfSpace) {
    const auto step = relative ? update_columns_2d_half_space<true> : update_columns_2d_half_space<false>;
    step(T, normals.data(), pos_i.data(), pos_j.data(), d, alpha, max_move, active, a.data(), b.data(), ya.data(),
         yb.data(), record, *this);
    return;
  }
#endif
  with_position_dim(dp, [&](auto tag) {
    constexpr int DP = decltype(tag)::value;
    const auto step = relative ? update_columns<DP, true> : update_columns<DP, false>;
    step(dp, T, normals.data(), pos_i.data(), pos_j.data(), d, alpha, mode, max_move, active, a.data(), b.data(),
         ya.data(), yb.data(), record, *this);
  });
}

}  // namespace turboadmm
