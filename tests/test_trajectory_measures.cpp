// The problem's own measures of a trajectory (objective, dynamics residual, box violation,
// minimum separation: problem/trajectory.hpp), which every status rests on, against
// independent textbook computations (dense Eigen expressions, brute force over pairs) for
// every state / input / position size the measures special-case and sizes they do not.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "turboadmm/turboadmm.hpp"

namespace turboadmm {
namespace {

Matrix random_matrix(std::mt19937& rng, int rows, int cols) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Matrix m(rows, cols);
  for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = u(rng);
  return m;
}

// N agents of state size n, input size m, position size dp (C picks the first dp states),
// random costs (PSD), boxes, references; and a trajectory that is *not* consistent with them
// (random states and inputs): every measure sees nonzero terms.
struct Case {
  Problem problem;
  Trajectory trajectory;
};

Case random_case(int N, int n, int m, int dp, int T, unsigned seed) {
  std::mt19937 rng(seed);
  Case c;
  Problem& p = c.problem;
  p.horizon = T;
  p.d_safe = 0.5;
  for (int i = 0; i < N; ++i) {
    AgentModel a;
    a.A = random_matrix(rng, n, n);
    a.B = random_matrix(rng, n, m);
    a.C = Matrix::Identity(dp, n);
    const Matrix q = random_matrix(rng, n, n), qt = random_matrix(rng, n, n), r = random_matrix(rng, m, m);
    a.Q = q * q.transpose();
    a.Q_T = qt * qt.transpose();
    a.R = r * r.transpose() + Matrix::Identity(m, m);
    a.x_min = -0.6 * Vector::Ones(n) + 0.1 * random_matrix(rng, n, 1);
    a.x_max = 0.6 * Vector::Ones(n) + 0.1 * random_matrix(rng, n, 1);
    a.u_min = -0.7 * Vector::Ones(m);
    a.u_max = 0.7 * Vector::Ones(m);
    a.x0 = random_matrix(rng, n, 1);
    a.reference = random_matrix(rng, n, T + 1);
    p.agents.push_back(a);
    c.trajectory.states.push_back(random_matrix(rng, n, T + 1) * (1.0 + i));
    c.trajectory.inputs.push_back(random_matrix(rng, m, T));
  }
  for (int i = 0; i < N; ++i)
    for (int j = i + 1; j < N; ++j) p.pairs.push_back({i, j});
  return c;
}

double reference_objective(const Problem& p, const Trajectory& x) {
  double f = 0.0;
  for (int i = 0; i < p.num_agents(); ++i) {
    const AgentModel& a = p.agents[i];
    for (int t = 0; t < p.horizon; ++t) {
      const Vector d = x.states[i].col(t) - a.reference.col(t);
      f += 0.5 * d.dot(a.Q * d) + 0.5 * x.inputs[i].col(t).dot(a.R * x.inputs[i].col(t));
    }
    const Vector d = x.states[i].col(p.horizon) - a.reference.col(p.horizon);
    f += 0.5 * d.dot(a.Q_T * d);
  }
  return f;
}

double reference_dynamics_residual(const Problem& p, const Trajectory& x) {
  double r = 0.0;
  for (int i = 0; i < p.num_agents(); ++i) {
    const AgentModel& a = p.agents[i];
    r = std::max(r, (x.states[i].col(0) - a.x0).cwiseAbs().maxCoeff());
    for (int t = 0; t < p.horizon; ++t)
      r = std::max(r, (x.states[i].col(t + 1) - a.A * x.states[i].col(t) - a.B * x.inputs[i].col(t))
                          .cwiseAbs()
                          .maxCoeff());
  }
  return r;
}

double reference_bound_violation(const Problem& p, const Trajectory& x) {
  double v = 0.0;
  for (int i = 0; i < p.num_agents(); ++i) {
    const AgentModel& a = p.agents[i];
    for (int t = 1; t <= p.horizon; ++t)
      v = std::max({v, (a.x_min - x.states[i].col(t)).maxCoeff(), (x.states[i].col(t) - a.x_max).maxCoeff()});
    for (int t = 0; t < p.horizon; ++t)
      v = std::max({v, (a.u_min - x.inputs[i].col(t)).maxCoeff(), (x.inputs[i].col(t) - a.u_max).maxCoeff()});
  }
  return v;
}

double reference_min_separation(const Problem& p, const Trajectory& x) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.num_agents(); ++i)
    for (int j = i + 1; j < p.num_agents(); ++j)
      for (int t = 0; t <= p.horizon; ++t)
        best = std::min(best, (p.agents[i].C * x.states[i].col(t) - p.agents[j].C * x.states[j].col(t)).norm());
  return best;
}

struct Sizes {
  int n, m, dp;
};

TEST(TrajectoryMeasures, AgreeWithTextbookFormulasForEverySize) {
  // (4, 2, 2) and (6, 3, 3): the double integrators; 2, 3, 4, 6 rows are fixed at compile
  // time, 1, 5 and 7 take the runtime path.
  const Sizes sizes[] = {{4, 2, 2}, {6, 3, 3}, {2, 2, 2}, {3, 3, 3}, {1, 1, 1}, {5, 3, 2}, {7, 5, 3}, {4, 1, 2}};
  unsigned seed = 1;
  for (const Sizes& s : sizes) {
    const Case c = random_case(4, s.n, s.m, s.dp, 7, seed++);
    const Problem& p = c.problem;
    const Trajectory& x = c.trajectory;
    const double f = reference_objective(p, x);
    EXPECT_NEAR(objective(p, x), f, 1e-12 * std::abs(f)) << s.n << " " << s.m;
    EXPECT_NEAR(dynamics_residual(p, x), reference_dynamics_residual(p, x), 1e-12) << s.n << " " << s.m;
    EXPECT_NEAR(bound_violation(p, x), reference_bound_violation(p, x), 1e-15) << s.n << " " << s.m;
    EXPECT_GT(bound_violation(p, x), 0.0);
    EXPECT_GT(dynamics_residual(p, x), 0.0);
    const Separation sep = min_separation(p, x);
    EXPECT_NEAR(sep.distance, reference_min_separation(p, x), 1e-12) << s.dp;
    // The reported pair and step hold that distance.
    const Vector gap = p.agents[sep.agent_i].C * x.states[sep.agent_i].col(sep.step) -
                       p.agents[sep.agent_j].C * x.states[sep.agent_j].col(sep.step);
    EXPECT_NEAR(gap.norm(), sep.distance, 1e-12);
  }
}

TEST(TrajectoryMeasures, AConsistentTrajectoryHasNoResidualAndItsRolloutsObjective) {
  Case c = random_case(3, 4, 2, 2, 9, 42);
  Trajectory& x = c.trajectory;
  x = rollout(c.problem, x.inputs);  // states from x0 and the inputs
  EXPECT_LE(dynamics_residual(c.problem, x), 1e-12);
  const double f = reference_objective(c.problem, x);
  EXPECT_NEAR(objective(c.problem, x), f, 1e-12 * std::abs(f));
}

}  // namespace
}  // namespace turboadmm
