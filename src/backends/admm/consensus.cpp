#include "turboadmm/backends/admm/consensus.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

// The multipliers θ_k ≥ 0 (scaled: Δr = θ1 n1 + θ2 n2 in r = a − b) of the elastic two-row
// step: min (ρ/4)‖Δr‖² + μ Σ_k max(0, s_k − n_kᵀΔr), κ = 2μ/ρ, s_k the shortfalls at r0,
// c = n1ᵀn2. Strictly convex: exactly one state per row — satisfied (θ = 0), saturated
// (θ = κ, still short) or tight (0 ≤ θ ≤ κ, on its boundary) — is consistent; they are tried
// in turn, the likely ones first.
void two_row_multipliers(double s1, double s2, double c, double kappa, double& theta1, double& theta2) {
  enum State { Zero, Full, Free };
  const double tol = 1e-12 * (1.0 + std::abs(s1) + std::abs(s2));
  constexpr State order[9][2] = {{Zero, Zero}, {Free, Zero}, {Zero, Free}, {Free, Free}, {Full, Zero},
                                 {Zero, Full}, {Full, Free}, {Free, Full}, {Full, Full}};
  for (const auto& g : order) {
    if ((g[0] == Full || g[1] == Full) && !std::isfinite(kappa)) continue;
    double t1 = g[0] == Full ? kappa : 0.0, t2 = g[1] == Full ? kappa : 0.0;
    if (g[0] == Free && g[1] == Free) {
      const double det = 1.0 - c * c;
      if (det < 1e-12) continue;  // parallel rows: one of them alone is the answer
      t1 = (s1 - c * s2) / det;
      t2 = (s2 - c * s1) / det;
    } else if (g[0] == Free) {
      t1 = s1 - c * t2;
    } else if (g[1] == Free) {
      t2 = s2 - c * t1;
    }
    const double q1 = s1 - t1 - c * t2, q2 = s2 - c * t1 - t2;  // shortfalls left
    const auto consistent = [&](State state, double theta, double q) {
      if (state == Zero) return q <= tol;
      if (state == Full) return q >= -tol;
      return theta >= -tol && theta <= kappa + tol;
    };
    if (consistent(g[0], t1, q1) && consistent(g[1], t2, q2)) {
      theta1 = std::max(t1, 0.0);
      theta2 = std::max(t2, 0.0);
      return;
    }
  }
  // Rounding left no state consistent (nearly opposite rows): the larger shortfall's row alone.
  theta1 = s1 >= s2 ? std::clamp(s1, 0.0, kappa) : 0.0;
  theta2 = s1 >= s2 ? 0.0 : std::clamp(s2, 0.0, kappa);
}

}  // namespace

double project_two_half_spaces(int dp, const double* n1, const double* n2, double d, double max_move, double* a,
                               double* b) {
  double s1 = d, s2 = d, c = 0.0;
  for (int k = 0; k < dp; ++k) s1 -= n1[k] * (a[k] - b[k]);
  const double kappa = 2.0 * max_move;
  double theta1 = 0.0, theta2 = 0.0;
  if (n2 == nullptr) {
    theta1 = std::clamp(s1, 0.0, kappa);
    s2 = -std::numeric_limits<double>::infinity();
  } else {
    for (int k = 0; k < dp; ++k) s2 -= n2[k] * (a[k] - b[k]), c += n1[k] * n2[k];
    two_row_multipliers(s1, s2, c, kappa, theta1, theta2);
  }
  for (int k = 0; k < dp; ++k) {
    const double half = 0.5 * (theta1 * n1[k] + (n2 != nullptr ? theta2 * n2[k] : 0.0));
    a[k] += half;
    b[k] -= half;
  }
  // A row held tight leaves its rounding (~1e-16) as "shortfall": that is no elastic slack
  // (the loop reads any shortfall > 0 as one), as the one-row step's exact arithmetic leaves none.
  const double left = std::max(s1 - theta1 - c * theta2, s2 - c * theta1 - theta2);
  return left <= 1e-12 * (1.0 + std::abs(d)) ? std::min(left, 0.0) : left;
}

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
                          PairProjection mode, double max_move, const IntervalRows& intervals) {
  a = pos_i;
  b = pos_j;
  ya.setZero();
  yb.setZero();
  shortfall = 0.0;
  const int T = static_cast<int>(a.cols()), dp = static_cast<int>(a.rows());
  for (int t = 0; t < T; ++t) {
    if (intervals.on()) {
      const double* n = intervals.normals->data() + dp * t;
      shortfall = std::max(shortfall, project_two_half_spaces(dp, n, t + 1 < T ? n + dp : nullptr, intervals.distance,
                                                              max_move, a.col(t).data(), b.col(t).data()));
      continue;
    }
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
                double* before, double* after, detail::kernels::PairMaxima& out, const double* interval_normals,
                int horizon, double interval_distance) {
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
    if (interval_normals != nullptr) {  // the rows of the intervals before and after the copy
      const double* in = interval_normals + o;
      out.shortfall = std::max(out.shortfall, project_two_half_spaces(dp, in, t + 1 < horizon ? in + dp : nullptr,
                                                                      interval_distance, max_move, VA, VB));
    } else {
      out.shortfall = std::max(out.shortfall, project_copy<DP>(dp, n + o, d, mode, max_move, VA, VB));
    }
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
                           const StepRecord* record, const IntervalRows& intervals) {
  const int dp = static_cast<int>(a.rows()), T = static_cast<int>(a.cols());
  const StepRun every_step{0, T};
  const StepRun* run = runs != nullptr ? runs->data() : &every_step;
  const int run_count = runs != nullptr ? static_cast<int>(runs->size()) : 1;
  detail::kernels::PairMaxima maxima;
  double* before = record != nullptr ? record->before : nullptr;
  double* after = record != nullptr ? record->after : nullptr;
  if (dp == 2 && mode == PairProjection::HalfSpace && !intervals.on()) {  // the kernel set's (vector_kernels.hpp)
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
             a.data(), b.data(), ya.data(), yb.data(), before, after, maxima,
             intervals.on() ? intervals.normals->data() : nullptr, T, intervals.distance);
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
