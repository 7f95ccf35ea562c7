#include "turboadmm/convexification/linearization.hpp"

#include <algorithm>
#include <limits>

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
// meet) or −1. A pair whose references meet in isolation — no third agent within 2·d_safe of
// their midpoint at their closest approach — passes on the side of its references' offset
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
    if ((refs[k].col(closest) - 0.5 * (pi + pj)).norm() < 2.0 * problem.d_safe) return 1.0;  // a crowd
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

}  // namespace

Vector tie_break_normal(const Problem& problem, const AgentPair& pair, int t) {
  return tie_break_normal(problem.agents[pair.i], problem.agents[pair.j], t, problem.horizon,
                          passing_side(problem, reference_positions(problem), pair.i, pair.j));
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
    Matrix normals(problem.position_dim(), T);
    for (int t = 1; t <= T; ++t) {
      const auto gap = positions[pair.i].col(t) - positions[pair.j].col(t);
      const double distance = gap.norm();
      if (distance > options.tie_break_distance && distance > 0.0) {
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
  return lin;
}

}  // namespace turboadmm
