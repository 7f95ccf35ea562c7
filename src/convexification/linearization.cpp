#include "turboadmm/convexification/linearization.hpp"

namespace turboadmm {

namespace {

// Relative reference velocity of the pair at step t (forward difference, backward at T).
Vector relative_reference_velocity(const AgentModel& ai, const AgentModel& aj, int t, int horizon) {
  const int t0 = t < horizon ? t : t - 1;
  const Vector vi = ai.C * (ai.reference.col(t0 + 1) - ai.reference.col(t0));
  const Vector vj = aj.C * (aj.reference.col(t0 + 1) - aj.reference.col(t0));
  return vi - vj;
}

// Deterministic normal for coincident positions (see linearization.hpp).
Vector tie_break_normal(const AgentModel& ai, const AgentModel& aj, int t, int horizon) {
  constexpr double tol = 1e-12;
  const Vector v = relative_reference_velocity(ai, aj, t, horizon);
  if (v.size() >= 2 && v.head(2).norm() > tol) {
    Vector n = Vector::Zero(v.size());
    n(0) = -v(1);
    n(1) = v(0);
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
  return tie_break_normal(problem.agents[pair.i], problem.agents[pair.j], t, problem.horizon);
}

Linearization linearize_pairs(const Problem& problem, const Trajectory& around,
                              const LinearizationOptions& options) {
  Linearization lin;
  const int T = problem.horizon;
  lin.normals.reserve(problem.pairs.size());
  for (const auto& pair : problem.pairs) {
    const auto& ai = problem.agents[pair.i];
    const auto& aj = problem.agents[pair.j];
    Matrix normals(problem.position_dim(), T);
    for (int t = 1; t <= T; ++t) {
      const Vector gap = ai.C * around.states[pair.i].col(t) - aj.C * around.states[pair.j].col(t);
      const double distance = gap.norm();
      if (distance > options.tie_break_distance && distance > 0.0) {
        normals.col(t - 1) = gap / distance;
      } else {
        normals.col(t - 1) = tie_break_normal(ai, aj, t, T);
        ++lin.tie_breaks;
      }
    }
    lin.normals.push_back(std::move(normals));
  }
  return lin;
}

}  // namespace turboadmm
