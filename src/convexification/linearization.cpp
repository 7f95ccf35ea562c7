#include "turboadmm/convexification/linearization.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "turboadmm/errors.hpp"
#include "turboadmm/problem/between_samples.hpp"
#include "turboadmm/problem/reachability.hpp"

namespace turboadmm {

namespace {

// Relative reference velocity of the pair at step t (forward difference, backward at T).
Vector relative_reference_velocity(const AgentModel& ai, const AgentModel& aj, int t, int horizon) {
  const int t0 = t < horizon ? t : t - 1;
  const Vector vi = ai.C * (ai.reference.col(t0 + 1) - ai.reference.col(t0));
  const Vector vj = aj.C * (aj.reference.col(t0 + 1) - aj.reference.col(t0));
  return vi - vj;
}

// C x_t of every agent at every step, each column as C * x.col(t) (the values the pair loops
// used to compute per pair and step); `states_of(i)` is agent i's n × (T+1) matrix.
template <class StatesOf>
std::vector<Matrix> agent_positions(const Problem& problem, StatesOf states_of) {
  std::vector<Matrix> positions(problem.agents.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    const Matrix& C = problem.agents[i].C;
    const Matrix& x = states_of(i);
    positions[i].resize(C.rows(), x.cols());
    for (Eigen::Index t = 0; t < x.cols(); ++t) positions[i].col(t).noalias() = C * x.col(t);
  }
  return positions;
}

std::vector<Matrix> reference_positions(const Problem& problem) {
  return agent_positions(problem, [&](size_t i) -> const Matrix& { return problem.agents[i].reference; });
}

// The side on which agent i passes agent j, +1 (rotated +90°: a roundabout when many agents
// meet) or −1. A pair whose references meet in isolation — no third agent k within
// d_ik + d_jk (2·d_safe without radii) of their midpoint at their closest approach — passes on the side of its references' offset
// there, the cheap local optimum (offset references keep their order). Pairs that meet in a
// crowd all take +1: a consistent rotation, where offset signs would conflict.
// `refs`: reference_positions(problem).
double passing_side(const Problem& problem, const std::vector<Matrix>& refs, int i, int j) {
  const AgentModel& ai = problem.agents[i];
  const AgentModel& aj = problem.agents[j];
  const int horizon = problem.horizon;
  int closest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int t = 0; t <= horizon; ++t) {
    const double d = (refs[i].col(t) - refs[j].col(t)).norm();
    if (d < best) best = d, closest = t;
  }
  const auto pi = refs[i].col(closest), pj = refs[j].col(closest);
  for (int k = 0; k < problem.num_agents(); ++k) {
    if (k == i || k == j) continue;
    const double near = problem.pair_distance(i, k) + problem.pair_distance(j, k);
    if ((refs[k].col(closest) - 0.5 * (pi + pj)).norm() < near) return 1.0;  // a crowd
  }
  const Vector v = relative_reference_velocity(ai, aj, std::min(closest, horizon), horizon);
  if (v.size() < 2) return 1.0;
  const Vector offset = pi - pj;
  const double across = -v(1) * offset(0) + v(0) * offset(1);  // offset · (v rotated +90°)
  return across < -1e-9 * std::max(1.0, v.head(2).norm()) ? -1.0 : 1.0;
}

// Deterministic normal for coincident positions (see linearization.hpp).
Vector tie_break_normal(const AgentModel& ai, const AgentModel& aj, int t, int horizon, double side) {
  constexpr double tol = 1e-12;
  const Vector v = relative_reference_velocity(ai, aj, t, horizon);
  if (v.size() >= 2 && v.head(2).norm() > tol) {
    Vector n = Vector::Zero(v.size());
    n(0) = -side * v(1);
    n(1) = side * v(0);
    return n.normalized();
  }
  const Vector start_gap = ai.C * ai.x0 - aj.C * aj.x0;
  if (start_gap.norm() > tol) return start_gap.normalized();
  Vector axis = Vector::Zero(ai.C.rows());
  axis(0) = 1.0;
  return axis;
}

// ‖u‖ at the input box corner farthest from 0 (inf when a bound is infinite).
double largest_input(const AgentModel& a) {
  return a.u_min.cwiseAbs().cwiseMax(a.u_max.cwiseAbs()).norm();
}

}  // namespace

double between_sample_margin(const Problem& problem) {
  double dt = 0.0;
  std::vector<double> largest;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const AgentModel& a = problem.agents[i];
    const double agent_dt = double_integrator_dt(a);
    const std::string field = "agents[" + std::to_string(i) + "]";
    if (agent_dt <= 0.0)
      throw InvalidInputError(field, "sub-sample constraints need double-integrator agents (the motion between "
                                     "samples is known exactly only for them)");
    if (!std::isfinite(largest_input(a)))
      throw InvalidInputError(field + ".u_max", "sub-sample constraints need finite input boxes (they bound how far "
                                                "the motion leaves the chord between samples)");
    dt = std::max(dt, agent_dt);
    largest.push_back(largest_input(a));
  }
  double margin = 0.0;
  for (const AgentPair& pair : problem.pairs)
    margin = std::max(margin, (largest[pair.i] + largest[pair.j]) * dt * dt / 8.0);
  return margin;
}

Vector tie_break_normal(const Problem& problem, const AgentPair& pair, int t) {
  return tie_break_normal(problem.agents[pair.i], problem.agents[pair.j], t, problem.horizon,
                          passing_side(problem, reference_positions(problem), pair.i, pair.j));
}

Vector closest_chord_point(const Eigen::Ref<const Vector>& r_from, const Eigen::Ref<const Vector>& r_to) {
  const Vector step = r_to - r_from;
  const double length2 = step.squaredNorm();
  const double s = length2 > 0.0 ? std::clamp(-r_from.dot(step) / length2, 0.0, 1.0) : 0.0;
  return r_from + s * step;
}

void add_interval_rows(const Problem& problem, const Trajectory& around, Linearization& lin,
                       const LinearizationOptions& options) {
  const int T = problem.horizon;
  lin.interval_margin = between_sample_margin(problem);
  lin.interval_normals.assign(problem.pairs.size(), Matrix(problem.position_dim(), T));
  for (size_t e = 0; e < problem.pairs.size(); ++e) {
    const AgentPair& pair = problem.pairs[e];
    const Matrix r = problem.agents[pair.i].C * around.states[pair.i] - problem.agents[pair.j].C * around.states[pair.j];
    const double threshold = options.tie_break_threshold(problem.pair_distance(pair));
    for (int k = 0; k < T; ++k) {
      const Vector c = closest_chord_point(r.col(k), r.col(k + 1));
      const double distance = c.norm();
      if (distance > threshold && distance > 0.0) {
        lin.interval_normals[e].col(k) = c / distance;
      } else {
        lin.interval_normals[e].col(k) = tie_break_normal(problem, pair, k + 1);
        ++lin.tie_breaks;
      }
    }
  }
}

Linearization linearize_pairs(const Problem& problem, const Trajectory& around,
                              const LinearizationOptions& options) {
  Linearization lin;
  const int T = problem.horizon;
  lin.normals.reserve(problem.pairs.size());
  const std::vector<Matrix> positions =
      agent_positions(problem, [&](size_t i) -> const Matrix& { return around.states[i]; });
  std::vector<Matrix> refs;  // reference positions, for the first tie-break
  for (const auto& pair : problem.pairs) {
    const auto& ai = problem.agents[pair.i];
    const auto& aj = problem.agents[pair.j];
    double side = 0.0;  // computed on first use: most pairs never need the tie-break
    const double threshold = options.tie_break_threshold(problem.pair_distance(pair));
    Matrix normals(problem.position_dim(), T);
    for (int t = 1; t <= T; ++t) {
      const auto gap = positions[pair.i].col(t) - positions[pair.j].col(t);
      const double distance = gap.norm();
      if (distance > threshold && distance > 0.0) {
        normals.col(t - 1) = gap / distance;
      } else {
        if (refs.empty()) refs = reference_positions(problem);
        if (side == 0.0) side = passing_side(problem, refs, pair.i, pair.j);
        normals.col(t - 1) = tie_break_normal(ai, aj, t, T, side);
        ++lin.tie_breaks;
      }
    }
    lin.normals.push_back(std::move(normals));
  }
  if (!problem.obstacles.empty()) {
    lin.obstacle_rows = plan_obstacle_rows(problem);
    linearize_obstacles(problem, around, lin.obstacle_rows, options);
  }
  return lin;
}

std::vector<ObstacleRows> plan_obstacle_rows(const Problem& problem) {
  std::vector<ObstacleRows> rows;
  if (problem.obstacles.empty()) return rows;
  const PositionBoxes reach = reachable_positions(problem);
  const int d = problem.position_dim(), T = problem.horizon;
  std::vector<Matrix> bounds;
  for (const Obstacle& o : problem.obstacles) bounds.push_back(obstacle_bounds(o));
  rows.resize(problem.agents.size());
  for (int i = 0; i < problem.num_agents(); ++i) {
    ObstacleRows& r = rows[static_cast<std::size_t>(i)];
    const double radius = problem.radius(i);
    for (int t = 1; t <= T; ++t)
      for (int o = 0; o < static_cast<int>(bounds.size()); ++o) {
        // Distance between the agent's reachable box and the obstacle's bounding box.
        double gap2 = 0.0;
        for (int k = 0; k < d; ++k) {
          const double lo = reach.lower[i](k, t - 1), hi = reach.upper[i](k, t - 1);
          const double gap = std::max({0.0, bounds[o](k, 0) - hi, lo - bounds[o](k, 1)});
          gap2 += gap * gap;
        }
        if (!(std::sqrt(gap2) > radius)) {  // NaN (unbounded boxes) keeps the row
          r.obstacle.push_back(o);
          r.step.push_back(t);
        }
      }
    r.normals.setZero(d, r.size());
    r.offsets.setZero(r.size());
  }
  return rows;
}

namespace {

// The side on which a path (positions d_p × (T+1)) passes an obstacle's centre c: the offset
// from c of the path's point nearest to it, less its component along the path there (unit);
// a path through c itself passes on the left (its direction rotated +90° in the first two
// coordinates, as the pairs' roundabout). Zero when the path stands still there.
Vector passing_direction(const Matrix& path, const Vector& c) {
  const Eigen::Index steps = path.cols(), d = path.rows();
  Eigen::Index nearest = 0;
  (path.colwise() - c).colwise().squaredNorm().minCoeff(&nearest);
  const Eigen::Index t0 = nearest + 1 < steps ? nearest : nearest - 1;
  Vector along = Vector::Zero(d);
  if (t0 >= 0 && steps > 1) along = path.col(t0 + 1) - path.col(t0);
  const double speed = along.norm();
  if (!(speed > 0.0)) return Vector::Zero(d);
  along /= speed;
  Vector side = path.col(nearest) - c;
  side -= side.dot(along) * along;
  if (side.norm() > 1e-9 * std::max(1.0, c.norm())) return side / side.norm();
  Vector left = Vector::Zero(d);
  if (d >= 2) left[0] = -along[1], left[1] = along[0];
  return left.norm() > 0.0 ? Vector(left / left.norm()) : Vector::Zero(d);
}

}  // namespace

void linearize_obstacles(const Problem& problem, const Trajectory& around, std::vector<ObstacleRows>& rows,
                         const LinearizationOptions& options) {
  for (int i = 0; i < static_cast<int>(rows.size()); ++i) {
    ObstacleRows& r = rows[static_cast<std::size_t>(i)];
    if (r.size() == 0) continue;
    const AgentModel& a = problem.agents[static_cast<std::size_t>(i)];
    const Matrix path = a.C * around.states[static_cast<std::size_t>(i)];
    const double passing = std::max(0.0, options.tie_break_fraction * (problem.radius(i) - options.tie_break_tolerance));
    for (int k = 0; k < r.size(); ++k) {
      const Obstacle& o = problem.obstacles[r.obstacle[k]];
      const ObstacleProximity near = obstacle_proximity(o, path.col(r.step[k]));
      r.normals.col(k) = near.normal;
      r.offsets[k] = near.offset + problem.radius(i);
      if (near.distance > passing) continue;
      // Inside (or, at a first linearization, within r_i): the side the path passes the obstacle
      // on, the same at every such step (the radial normal turns half a circle across the
      // obstacle, more than an agent can follow; just outside, the closest point's normal still
      // faces the path, entry side before the obstacle and exit side after it).
      const Vector side = passing_direction(path, obstacle_centre(o));
      if (side.size() == 0 || !(side.norm() > 0.0)) continue;
      r.normals.col(k) = side;
      r.offsets[k] = obstacle_support(o, side) + problem.radius(i);
    }
  }
}

}  // namespace turboadmm
