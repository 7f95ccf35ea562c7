#include "turboadmm/backends/admm/consensus.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

// The pair set's (clipped) projection of one copy (va, vb) in place, on raw arrays of dp entries
// (dp fixed at compile time where it is not 0): no temporaries, so the pair phase never
// allocates. Returns the copy's shortfall d − nᵀ(a − b) (half-space) or d − ‖a − b‖ (exact).
// The half-space projection keeps the midpoint and moves a and b apart along ±n (the set's
// normal in (a, b) space is (n, −n), of squared norm 2); the exact one keeps the midpoint and
// pushes them apart along their difference (along n when they coincide: no direction of their own).
template <int DP>
double project_copy(int dp_runtime, const double* n, double d, PairProjection mode, double max_move, double* va,
                    double* vb) {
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
// 2D and 3D cases: this loop runs for every (pair, step) in every ADMM iteration.
template <int DP>
void update_columns(int dp_runtime, int T, const double* n, const double* pi, const double* pj, double d, double alpha,
                    PairProjection mode, bool relative, double max_move, const unsigned char* active, double* a,
                    double* b, double* ya, double* yb, PairConsensus& out) {
  const int dp = DP > 0 ? DP : dp_runtime;
  double primal = 0.0, change = 0.0, position = 0.0, dual = 0.0, shortfall = 0.0;
  double ha[kMaxPositionDim] = {}, hb[kMaxPositionDim] = {}, va[kMaxPositionDim] = {}, vb[kMaxPositionDim] = {};
  for (int t = 0; t < T; ++t) {
    if (active != nullptr && active[t] == 0) continue;  // a copy out of the consensus: stays 0
    const int o = t * dp;
    for (int k = 0; k < dp; ++k) {
      ha[k] = alpha * pi[o + k] + (1.0 - alpha) * a[o + k];  // over-relaxed C x
      hb[k] = alpha * pj[o + k] + (1.0 - alpha) * b[o + k];
      va[k] = ha[k] + ya[o + k];
      vb[k] = hb[k] + yb[o + k];
    }
    shortfall = std::max(shortfall, project_copy<DP>(dp, n + o, d, mode, max_move, va, vb));
    for (int k = 0; k < dp; ++k) {
      ya[o + k] += ha[k] - va[k];
      yb[o + k] += hb[k] - vb[k];
      change = std::max(change, std::max(std::abs(va[k] - a[o + k]), std::abs(vb[k] - b[o + k])));
      primal = std::max(primal, std::max(std::abs(pi[o + k] - va[k]), std::abs(pj[o + k] - vb[k])));
      a[o + k] = va[k];
      b[o + k] = vb[k];
      if (!relative) continue;  // the next two only enter the eps_rel part of the tolerances
      position = std::max(position, std::max(std::max(std::abs(pi[o + k]), std::abs(pj[o + k])),
                                             std::max(std::abs(va[k]), std::abs(vb[k]))));
      dual = std::max(dual, std::max(std::abs(ya[o + k]), std::abs(yb[o + k])));
    }
  }
  out.primal = primal;
  out.change = change;
  out.position = position;
  out.dual = dual;
  out.shortfall = shortfall;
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
                           PairProjection mode, bool relative, double max_move, const unsigned char* active) {
  const int dp = static_cast<int>(a.rows()), T = static_cast<int>(a.cols());
  with_position_dim(dp, [&](auto tag) {
    update_columns<decltype(tag)::value>(dp, T, normals.data(), pos_i.data(), pos_j.data(), d, alpha, mode, relative,
                                         max_move, active, a.data(), b.data(), ya.data(), yb.data(), *this);
  });
}

}  // namespace turboadmm
