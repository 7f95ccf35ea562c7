#include "turboadmm/problem/reachability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace turboadmm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRelativeWidening = 1e-9, kAbsoluteWidening = 1e-12;

// An interval vector as centre ± radius; an infinite radius is an unbounded component.
struct Interval {
  Vector centre, radius;
};

// out = |M| r without 0·inf = NaN: a zero coefficient contributes nothing, whatever r holds.
void abs_times(const Matrix& M, const Vector& r, Vector& out) {
  out.setZero(M.rows());
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index k = 0; k < M.cols(); ++k)
      if (M(i, k) != 0.0) out[i] += std::abs(M(i, k)) * r[k];
}

// out = M c with infinite components of c only where M uses them (and then an infinite radius follows).
void finite_times(const Matrix& M, const Interval& x, Vector& out) {
  out.setZero(M.rows());
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index k = 0; k < M.cols(); ++k)
      if (M(i, k) != 0.0 && std::isfinite(x.radius[k])) out[i] += M(i, k) * x.centre[k];
}

Interval from_box(const Vector& lo, const Vector& hi) {
  Interval b{Vector::Zero(lo.size()), Vector::Constant(lo.size(), kInf)};
  for (Eigen::Index k = 0; k < lo.size(); ++k)
    if (std::isfinite(lo[k]) && std::isfinite(hi[k])) b.centre[k] = 0.5 * (lo[k] + hi[k]), b.radius[k] = 0.5 * (hi[k] - lo[k]);
  return b;
}

// y = M x ⊕ N u over the intervals, widened for rounding (`part`: scratch of y's size).
void affine(const Matrix& M, const Interval& x, const Matrix& N, const Interval& u, Interval& y, Vector& part) {
  finite_times(M, x, y.centre);
  finite_times(N, u, part);
  y.centre += part;
  abs_times(M, x.radius, y.radius);
  abs_times(N, u.radius, part);
  y.radius += part;
  for (Eigen::Index k = 0; k < y.radius.size(); ++k)
    if (std::isfinite(y.radius[k]))
      y.radius[k] += kRelativeWidening * (std::abs(y.centre[k]) + y.radius[k]) + kAbsoluteWidening;
}

// x ∩ [lo, hi] per component (a feasible trajectory's x_t lies in both).
void intersect(Interval& x, const Vector& lo, const Vector& hi) {
  for (Eigen::Index k = 0; k < x.centre.size(); ++k) {
    const double a = std::isfinite(x.radius[k]) ? x.centre[k] - x.radius[k] : -kInf;
    const double b = std::isfinite(x.radius[k]) ? x.centre[k] + x.radius[k] : kInf;
    const double l = std::max(a, lo[k]), h = std::min(b, hi[k]);
    if (!(l <= h)) continue;  // empty: the agent's own QP is infeasible; keep the wider interval
    if (std::isfinite(l) && std::isfinite(h)) {
      x.centre[k] = 0.5 * (l + h);
      x.radius[k] = 0.5 * (h - l);
    }
  }
}

}  // namespace

PositionBoxes reachable_positions(const Problem& p) {
  PositionBoxes boxes;
  const int T = p.horizon;
  for (const AgentModel& a : p.agents) {
    const Interval u = from_box(a.u_min, a.u_max);
    Interval x{a.x0, Vector::Zero(a.state_dim())}, next{x}, pos{Vector(a.position_dim()), Vector(a.position_dim())};
    Vector part(a.state_dim());
    Matrix lo(a.position_dim(), T), hi(a.position_dim(), T);
    for (int t = 1; t <= T; ++t) {
      affine(a.A, x, a.B, u, next, part);
      std::swap(x, next);
      intersect(x, a.x_min, a.x_max);
      finite_times(a.C, x, pos.centre);
      abs_times(a.C, x.radius, pos.radius);
      for (int k = 0; k < a.position_dim(); ++k) {
        const bool bounded = std::isfinite(pos.radius[k]);
        lo(k, t - 1) = bounded ? pos.centre[k] - pos.radius[k] : -kInf;
        hi(k, t - 1) = bounded ? pos.centre[k] + pos.radius[k] : kInf;
      }
    }
    boxes.lower.push_back(std::move(lo));
    boxes.upper.push_back(std::move(hi));
  }
  return boxes;
}

double box_distance(const PositionBoxes& b, int i, int j, int t) {
  double squared = 0.0;
  for (Eigen::Index k = 0; k < b.lower[i].rows(); ++k) {
    const double gap = std::max({0.0, b.lower[j](k, t - 1) - b.upper[i](k, t - 1), b.lower[i](k, t - 1) - b.upper[j](k, t - 1)});
    squared += gap * gap;  // an unbounded side gives a gap of 0 (−inf − x < 0), never inf
  }
  return std::sqrt(squared);
}

std::vector<std::vector<unsigned char>> reachable_pair_steps(const Problem& p, const PositionBoxes& boxes,
                                                             double margin, double factor) {
  std::vector<std::vector<unsigned char>> reachable;
  reachable_pair_steps(p, boxes, margin, factor, reachable);
  return reachable;
}

void reachable_pair_steps(const Problem& p, const PositionBoxes& boxes, double margin, double factor,
                          std::vector<std::vector<unsigned char>>& reachable) {
  reachable.resize(p.pairs.size());
  for (size_t e = 0; e < p.pairs.size(); ++e) {
    const double distance = (1.0 + factor) * p.pair_distance(p.pairs[e]) + margin;
    reachable[e].resize(static_cast<size_t>(p.horizon));
    for (int t = 1; t <= p.horizon; ++t)
      reachable[e][t - 1] = box_distance(boxes, p.pairs[e].i, p.pairs[e].j, t) <= distance ? 1 : 0;
  }
}

}  // namespace turboadmm
