#include "turboadmm/problem/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/position_columns.hpp"

namespace turboadmm {

Trajectory reference_trajectory(const Problem& problem) {
  Trajectory traj;
  for (const auto& agent : problem.agents) {
    Matrix states = agent.reference;
    states.col(0) = agent.x0;
    traj.states.push_back(std::move(states));
    traj.inputs.push_back(Matrix::Zero(agent.input_dim(), problem.horizon));
  }
  return traj;
}

Trajectory rollout(const Problem& problem, const std::vector<Matrix>& inputs) {
  Trajectory traj;
  traj.inputs = inputs;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    Matrix x(a.state_dim(), problem.horizon + 1);
    x.col(0) = a.x0;
    for (int t = 0; t < problem.horizon; ++t) x.col(t + 1) = a.A * x.col(t) + a.B * inputs[i].col(t);
    traj.states.push_back(std::move(x));
  }
  return traj;
}

// These run at every period of the ADMM loop: one matrix product per agent and term (over all
// steps at once) instead of a small product per step, whose call overhead dominated.
double objective(const Problem& problem, const Trajectory& traj) {
  double f = 0.0;
  const int T = problem.horizon;
  Matrix dx, weighted;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    dx = traj.states[i] - a.reference;
    weighted.noalias() = a.Q * dx.leftCols(T);
    f += 0.5 * dx.leftCols(T).cwiseProduct(weighted).sum();
    f += 0.5 * dx.col(T).dot(a.Q_T * dx.col(T));
    weighted.noalias() = a.R * traj.inputs[i];
    f += 0.5 * traj.inputs[i].cwiseProduct(weighted).sum();
  }
  return f;
}

double dynamics_residual(const Problem& problem, const Trajectory& traj) {
  double r = 0.0;
  const int T = problem.horizon;
  Matrix next;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    const Matrix& x = traj.states[i];
    r = std::max(r, (x.col(0) - a.x0).cwiseAbs().maxCoeff());
    next.noalias() = a.A * x.leftCols(T);
    next.noalias() += a.B * traj.inputs[i];
    r = std::max(r, (x.rightCols(T) - next).cwiseAbs().maxCoeff());
  }
  return r;
}

namespace {
double box_excess(const Matrix& values, const Vector& lo, const Vector& hi, int first_col) {
  double v = 0.0;
  for (Eigen::Index t = first_col; t < values.cols(); ++t)
    for (Eigen::Index k = 0; k < values.rows(); ++k)
      v = std::max({v, lo(k) - values(k, t), values(k, t) - hi(k)});
  return v;
}
}  // namespace

double bound_violation(const Problem& problem, const Trajectory& traj) {
  double v = 0.0;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    v = std::max(v, box_excess(traj.states[i], a.x_min, a.x_max, 1));  // x_0 is given, not boxed
    v = std::max(v, box_excess(traj.inputs[i], a.u_min, a.u_max, 0));
  }
  return v;
}

Separation min_separation(const Problem& problem, const Trajectory& traj) {
  Separation best;
  best.distance = std::numeric_limits<double>::infinity();
  std::vector<Matrix> positions(problem.agents.size());  // C x_t, t = 0..T, once per agent
  for (size_t i = 0; i < positions.size(); ++i) positions[i].noalias() = problem.agents[i].C * traj.states[i];
  const int dp = problem.position_dim();
  // Squared distances, one square root at the end (sqrt is monotone: the same minimum).
  double best2 = std::numeric_limits<double>::infinity();
  std::vector<double> d2(static_cast<size_t>(problem.horizon) + 1);
  for (const auto& pair : problem.pairs) {
    detail::squared_distances(positions[pair.i].data(), positions[pair.j].data(), dp, problem.horizon + 1, d2.data());
    for (int t = 0; t <= problem.horizon; ++t)
      if (d2[t] < best2) best2 = d2[t], best = {0.0, pair.i, pair.j, t};
  }
  best.distance = std::sqrt(best2);
  return best;
}

double mean_terminal_error(const Problem& problem, const Trajectory& traj) {
  double sum = 0.0;
  const int T = problem.horizon;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    sum += (a.C * (traj.states[i].col(T) - a.reference.col(T))).norm();
  }
  return problem.agents.empty() ? 0.0 : sum / problem.num_agents();
}

}  // namespace turboadmm
