#include "turboadmm/problem/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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

double objective(const Problem& problem, const Trajectory& traj) {
  double f = 0.0;
  const int T = problem.horizon;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    for (int t = 0; t < T; ++t) {
      const Vector dx = traj.states[i].col(t) - a.reference.col(t);
      f += 0.5 * dx.dot(a.Q * dx) + 0.5 * traj.inputs[i].col(t).dot(a.R * traj.inputs[i].col(t));
    }
    const Vector dxT = traj.states[i].col(T) - a.reference.col(T);
    f += 0.5 * dxT.dot(a.Q_T * dxT);
  }
  return f;
}

double dynamics_residual(const Problem& problem, const Trajectory& traj) {
  double r = 0.0;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    const Matrix& x = traj.states[i];
    r = std::max(r, (x.col(0) - a.x0).cwiseAbs().maxCoeff());
    for (int t = 0; t < problem.horizon; ++t)
      r = std::max(r, (x.col(t + 1) - a.A * x.col(t) - a.B * traj.inputs[i].col(t)).cwiseAbs().maxCoeff());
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
  for (const auto& pair : problem.pairs) {
    const auto& ai = problem.agents[pair.i];
    const auto& aj = problem.agents[pair.j];
    for (int t = 0; t <= problem.horizon; ++t) {
      const double d = (ai.C * traj.states[pair.i].col(t) - aj.C * traj.states[pair.j].col(t)).norm();
      if (d < best.distance) best = {d, pair.i, pair.j, t};
    }
  }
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
