#include "turboadmm/admm/consensus.hpp"

#include <algorithm>
#include <cmath>

namespace turboadmm {

void project_half_space(const Eigen::Ref<const Vector>& n, double d, Eigen::Ref<Vector> a, Eigen::Ref<Vector> b) {
  const double gap = n.dot(a - b);
  if (gap >= d) return;
  // The set's normal in (a, b) space is (n, −n), of squared norm 2.
  const double half = 0.5 * (d - gap);
  a += half * n;
  b -= half * n;
}

void project_exact(const Eigen::Ref<const Vector>& n, double d, Eigen::Ref<Vector> a, Eigen::Ref<Vector> b) {
  const double dist = (a - b).norm();
  if (dist >= d) return;
  const Vector mid = 0.5 * (a + b);
  // Coincident copies have no direction of their own: use the linearization's normal.
  const Vector dir = dist > 1e-12 ? Vector((a - b) / dist) : Vector(n);
  a = mid + 0.5 * d * dir;
  b = mid - 0.5 * d * dir;
}

void PairConsensus::resize(int position_dim, int horizon) {
  for (Matrix* m : {&a, &b, &ya, &yb}) m->setZero(position_dim, horizon);
}

namespace {

void project(PairProjection mode, const Eigen::Ref<const Vector>& n, double d, Eigen::Ref<Vector> a,
             Eigen::Ref<Vector> b) {
  if (mode == PairProjection::HalfSpace)
    project_half_space(n, d, a, b);
  else
    project_exact(n, d, a, b);
}

}  // namespace

void PairConsensus::reset(const Matrix& normals, const Matrix& pos_i, const Matrix& pos_j, double d,
                          PairProjection mode) {
  a = pos_i;
  b = pos_j;
  ya.setZero();
  yb.setZero();
  for (int t = 0; t < a.cols(); ++t) project(mode, normals.col(t), d, a.col(t), b.col(t));
  primal = change = dual = 0.0;
  position = std::max({pos_i.lpNorm<Eigen::Infinity>(), pos_j.lpNorm<Eigen::Infinity>(),
                       a.lpNorm<Eigen::Infinity>(), b.lpNorm<Eigen::Infinity>()});
}

void PairConsensus::update(const Matrix& normals, const Matrix& pos_i, const Matrix& pos_j, double d, double alpha,
                           PairProjection mode) {
  const int dp = static_cast<int>(a.rows());
  primal = change = position = dual = 0.0;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> va(dp), vb(dp), ha(dp), hb(dp);  // no heap: d_p ≤ 3
  for (int t = 0; t < a.cols(); ++t) {
    ha = alpha * pos_i.col(t) + (1.0 - alpha) * a.col(t);  // over-relaxed C x
    hb = alpha * pos_j.col(t) + (1.0 - alpha) * b.col(t);
    va = ha + ya.col(t);
    vb = hb + yb.col(t);
    project(mode, normals.col(t), d, va, vb);
    ya.col(t) += ha - va;
    yb.col(t) += hb - vb;
    change = std::max({change, (va - a.col(t)).lpNorm<Eigen::Infinity>(), (vb - b.col(t)).lpNorm<Eigen::Infinity>()});
    a.col(t) = va;
    b.col(t) = vb;
    primal = std::max({primal, (pos_i.col(t) - va).lpNorm<Eigen::Infinity>(),
                       (pos_j.col(t) - vb).lpNorm<Eigen::Infinity>()});
    position = std::max({position, pos_i.col(t).lpNorm<Eigen::Infinity>(), pos_j.col(t).lpNorm<Eigen::Infinity>(),
                         va.lpNorm<Eigen::Infinity>(), vb.lpNorm<Eigen::Infinity>()});
    dual = std::max({dual, ya.col(t).lpNorm<Eigen::Infinity>(), yb.col(t).lpNorm<Eigen::Infinity>()});
  }
}

}  // namespace turboadmm
