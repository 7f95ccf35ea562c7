#include "turboadmm/backends/admm/consensus.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>


#include "common/vector_kernels.hpp"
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

// The pair step on raw column-major d_p × T storage for one run of steps [first, first + count),
// d_p fixed at compile time for the usual 2D and 3D cases. Each copy is read into locals,
// computed, and written back once: through the raw pointers (which could alias, for all the
// compiler knows) every store would otherwise force the next reads again. `before`/`after`
// (optional) receive the run's (a, b, y_a, y_b) as four blocks of d_p·count entries.
template <int DP, bool kRelative>
void update_run(int dp_runtime, int first, int count, const double* n, const double* pi, const double* pj, double d,
                double alpha, PairProjection mode, double max_move, double* a, double* b, double* ya, double* yb,
                double* before, double* after, detail::kernels::PairMaxima& out) {
  constexpr int kDim = DP > 0 ? DP : kMaxPositionDim;
  const int dp = DP > 0 ? DP : dp_runtime;
  const int len = dp * count;  // a record block
  for (int t = first; t < first + count; ++t) {
    const int o = t * dp, r = (t - first) * dp;
    double A[kDim], B[kDim], YA[kDim], YB[kDim], PI[kDim], PJ[kDim], VA[kDim], VB[kDim], HA[kDim], HB[kDim];
    for (int k = 0; k < dp; ++k) {
      A[k] = a[o + k], B[k] = b[o + k], YA[k] = ya[o + k], YB[k] = yb[o + k];
      PI[k] = pi[o + k], PJ[k] = pj[o + k];
    }
    if (before != nullptr)
      for (int k = 0; k < dp; ++k)
        before[r + k] = A[k], before[len + r + k] = B[k], before[2 * len + r + k] = YA[k], before[3 * len + r + k] = YB[k];
    for (int k = 0; k < dp; ++k) {
      HA[k] = alpha * PI[k] + (1.0 - alpha) * A[k];  // over-relaxed C x
      HB[k] = alpha * PJ[k] + (1.0 - alpha) * B[k];
      VA[k] = HA[k] + YA[k];
      VB[k] = HB[k] + YB[k];
    }
    out.shortfall = std::max(out.shortfall, project_copy<DP>(dp, n + o, d, mode, max_move, VA, VB));
    for (int k = 0; k < dp; ++k) {
      YA[k] += HA[k] - VA[k];
      YB[k] += HB[k] - VB[k];
      out.change = std::max(out.change, std::max(std::abs(VA[k] - A[k]), std::abs(VB[k] - B[k])));
      out.primal = std::max(out.primal, std::max(std::abs(PI[k] - VA[k]), std::abs(PJ[k] - VB[k])));
      if (kRelative) {  // the next two only enter the eps_rel part of the tolerances
        out.position = std::max(out.position, std::max(std::max(std::abs(PI[k]), std::abs(PJ[k])),
                                                       std::max(std::abs(VA[k]), std::abs(VB[k]))));
        out.dual = std::max(out.dual, std::max(std::abs(YA[k]), std::abs(YB[k])));
      }
      a[o + k] = VA[k], b[o + k] = VB[k], ya[o + k] = YA[k], yb[o + k] = YB[k];
    }
    if (after != nullptr)
      for (int k = 0; k < dp; ++k)
        after[r + k] = VA[k], after[len + r + k] = VB[k], after[2 * len + r + k] = YA[k], after[3 * len + r + k] = YB[k];
  }
}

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
                           PairProjection mode, bool relative, double max_move, const std::vector<StepRun>* runs,
                           const StepRecord* record) {
  const int dp = static_cast<int>(a.rows()), T = static_cast<int>(a.cols());
  const StepRun every_step{0, T};
  const StepRun* run = runs != nullptr ? runs->data() : &every_step;
  const int run_count = runs != nullptr ? static_cast<int>(runs->size()) : 1;
  detail::kernels::PairMaxima maxima;
  double* before = record != nullptr ? record->before : nullptr;
  double* after = record != nullptr ? record->after : nullptr;
  if (dp == 2 && mode == PairProjection::HalfSpace) {  // the kernel set's (vector_kernels.hpp)
    const detail::kernels::PairArrays arrays{normals.data(), pos_i.data(), pos_j.data(), a.data(), b.data(),
                                             ya.data(),      yb.data(),    before,       after,    d,
                                             alpha,          max_move};
    detail::kernels::active().pair_step_2d(arrays, run, run_count, relative, maxima);
  } else {
    with_position_dim(dp, [&](auto tag) {
      constexpr int DP = decltype(tag)::value;
      const auto step = relative ? update_run<DP, true> : update_run<DP, false>;
      for (int k = 0; k < run_count; ++k) {
        step(dp, run[k].first, run[k].count, normals.data(), pos_i.data(), pos_j.data(), d, alpha, mode, max_move,
             a.data(), b.data(), ya.data(), yb.data(), before, after, maxima);
        if (before != nullptr) before += 4 * dp * run[k].count;
        if (after != nullptr) after += 4 * dp * run[k].count;
      }
    });
  }
  primal = maxima.primal;
  change = maxima.change;
  position = maxima.position;
  dual = maxima.dual;
  shortfall = maxima.shortfall;
}

}  // namespace turboadmm
