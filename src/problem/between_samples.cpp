#include "turboadmm/problem/between_samples.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

bool near(const Matrix& a, const Matrix& b) {
  return (a - b).cwiseAbs().maxCoeff() <= 1e-12 * std::max(1.0, b.cwiseAbs().maxCoeff());
}

// The position of agent i at fraction s ∈ (0, 1) of interval t.
Vector position_between(const AgentModel& a, double dt, const Matrix& x, const Matrix& u, Eigen::Index t, double s) {
  if (dt > 0.0) {
    const Eigen::Index d = a.position_dim();
    const double tau = s * dt;
    return x.col(t).head(d) + tau * x.col(t).segment(d, d) + 0.5 * tau * tau * u.col(t);
  }
  return (1.0 - s) * (a.C * x.col(t)) + s * (a.C * x.col(t + 1));
}

// Pair e's smallest distance at the `subsamples` interior points of interval t, both agents
// double integrators (time steps dt_i, dt_j): p + v τ + u τ²/2 from the raw arrays.
double closest_between_double_integrators(const Problem& p, const Trajectory& traj, const AgentPair& e, double dt_i,
                                          double dt_j, Eigen::Index t, int subsamples) {
  const Eigen::Index d = p.agents[e.i].position_dim();
  const double *xi = traj.states[e.i].col(t).data(), *xj = traj.states[e.j].col(t).data();
  const double *ui = traj.inputs[e.i].col(t).data(), *uj = traj.inputs[e.j].col(t).data();
  double closest2 = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= subsamples; ++k) {
    const double s = static_cast<double>(k) / (subsamples + 1), ti = s * dt_i, tj = s * dt_j;
    double d2 = 0.0;
    for (Eigen::Index c = 0; c < d; ++c) {
      const double g = (xi[c] + ti * xi[d + c] + 0.5 * ti * ti * ui[c]) - (xj[c] + tj * xj[d + c] + 0.5 * tj * tj * uj[c]);
      d2 += g * g;
    }
    closest2 = std::min(closest2, d2);
  }
  return std::sqrt(closest2);
}

}  // namespace

double double_integrator_dt(const AgentModel& a) {
  const Eigen::Index d = a.position_dim(), n = a.state_dim(), m = a.input_dim();
  if (d < 1 || n != 2 * d || m != d || a.A.rows() != n || a.A.cols() != n || a.B.rows() != n) return 0.0;
  const double dt = a.A(0, d);
  if (!(dt > 0.0) || !std::isfinite(dt)) return 0.0;
  Matrix A = Matrix::Identity(n, n), B = Matrix::Zero(n, m), C = Matrix::Zero(d, n);
  A.topRightCorner(d, d) = dt * Matrix::Identity(d, d);
  B.topRows(d) = 0.5 * dt * dt * Matrix::Identity(d, d);
  B.bottomRows(d) = dt * Matrix::Identity(d, d);
  C.leftCols(d).setIdentity();
  return near(a.A, A) && near(a.B, B) && near(a.C, C) ? dt : 0.0;
}

BetweenSamples min_separation_between_samples(const Problem& p, const Trajectory& traj, int subsamples) {
  if (subsamples < 1) throw InvalidInputError("subsamples", "must be >= 1");
  const int N = p.num_agents();
  if (static_cast<int>(traj.states.size()) != N || static_cast<int>(traj.inputs.size()) != N)
    throw InvalidInputError("trajectory", "expected " + std::to_string(N) + " agents");
  const Eigen::Index K = traj.inputs.empty() ? 0 : traj.inputs[0].cols();
  std::vector<double> dt(static_cast<size_t>(N));
  BetweenSamples out;
  out.exact = true;
  for (int i = 0; i < N; ++i) {
    const AgentModel& a = p.agents[i];
    if (traj.states[i].rows() != a.state_dim() || traj.states[i].cols() != K + 1 ||
        traj.inputs[i].rows() != a.input_dim() || traj.inputs[i].cols() != K)
      throw InvalidInputError("trajectory[" + std::to_string(i) + "]",
                              "expected " + std::to_string(K + 1) + " states and " + std::to_string(K) + " inputs");
    dt[i] = double_integrator_dt(a);
    out.exact = out.exact && dt[i] > 0.0;
  }
  out.closest.distance = std::numeric_limits<double>::infinity();
  if (out.exact) {  // the solver's gate calls this per check: no allocation per evaluation
    for (Eigen::Index t = 0; t < K; ++t)
      for (const AgentPair& e : p.pairs) {
        const double d = closest_between_double_integrators(p, traj, e, dt[e.i], dt[e.j], t, subsamples);
        const double required = p.pair_distance(e);
        if (d - required < out.closest.clearance()) out.closest = {d, e.i, e.j, static_cast<int>(t), required};
      }
    return out;
  }
  for (Eigen::Index t = 0; t < K; ++t)
    for (int k = 1; k <= subsamples; ++k) {
      const double s = static_cast<double>(k) / (subsamples + 1);
      for (const AgentPair& e : p.pairs) {
        const double d = (position_between(p.agents[e.i], dt[e.i], traj.states[e.i], traj.inputs[e.i], t, s) -
                          position_between(p.agents[e.j], dt[e.j], traj.states[e.j], traj.inputs[e.j], t, s))
                             .norm();
        const double required = p.pair_distance(e);
        if (d - required < out.closest.clearance()) out.closest = {d, e.i, e.j, static_cast<int>(t), required};
      }
    }
  return out;
}

}  // namespace turboadmm
