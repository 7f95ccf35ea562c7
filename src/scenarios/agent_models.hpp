#pragma once
// Agent models and the portable random numbers of the built-in scenarios. Internal header.
#include <cstdint>
#include <random>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

// Uniform in [-1, 1) from the portable 64-bit Mersenne Twister (std::uniform_real_distribution
// is implementation-defined, so we map the raw bits ourselves).
inline double symmetric_unit(std::mt19937_64& rng) {
  const double unit = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return 2.0 * unit - 1.0;
}

struct IntegratorLimits {
  double dt = 1.0;
  double position_bound = 10.0, velocity_bound = 2.0, input_bound = 1.0;
  double position_weight = 1.0, velocity_weight = 0.1, terminal_factor = 10.0, input_weight = 0.1;
};

// Exact discretization of the double integrator in `dims` dimensions, x = (p, v), u = a.
inline AgentModel double_integrator(int dims, const IntegratorLimits& o) {
  AgentModel a;
  const int n = 2 * dims;
  a.A = Matrix::Identity(n, n);
  a.B = Matrix::Zero(n, dims);
  a.C = Matrix::Zero(dims, n);
  Vector q(n), x_max(n);
  for (int d = 0; d < dims; ++d) {
    a.A(d, dims + d) = o.dt;
    a.B(d, d) = 0.5 * o.dt * o.dt;
    a.B(dims + d, d) = o.dt;
    a.C(d, d) = 1.0;
    q(d) = o.position_weight, q(dims + d) = o.velocity_weight;
    x_max(d) = o.position_bound, x_max(dims + d) = o.velocity_bound;
  }
  a.Q = q.asDiagonal();
  a.Q_T = o.terminal_factor * a.Q;
  a.R = o.input_weight * Matrix::Identity(dims, dims);
  a.x_max = x_max;
  a.x_min = -x_max;
  a.u_max = Vector::Constant(dims, o.input_bound);
  a.u_min = -a.u_max;
  return a;
}

// The single integrator in `dims` dimensions, x = p, u = v (velocity_bound bounds u).
inline AgentModel single_integrator(int dims, const IntegratorLimits& o) {
  AgentModel a;
  a.A = Matrix::Identity(dims, dims);
  a.B = o.dt * Matrix::Identity(dims, dims);
  a.C = Matrix::Identity(dims, dims);
  a.Q = o.position_weight * Matrix::Identity(dims, dims);
  a.Q_T = o.terminal_factor * a.Q;
  a.R = o.input_weight * Matrix::Identity(dims, dims);
  a.x_max = Vector::Constant(dims, o.position_bound);
  a.x_min = -a.x_max;
  a.u_max = Vector::Constant(dims, o.velocity_bound);
  a.u_min = -a.u_max;
  return a;
}

// Starts at rest at `start`, reference the straight line to `goal` at constant velocity over
// the horizon (velocity entries filled when the state has them: x = (p, v)).
inline void set_start_and_reference(AgentModel& a, const Vector& start, const Vector& goal, int horizon, double dt) {
  const int n = a.state_dim(), dims = static_cast<int>(start.size());
  const Vector velocity = (goal - start) / (horizon * dt);
  a.x0 = Vector::Zero(n);
  a.x0.head(dims) = start;
  a.reference = Matrix::Zero(n, horizon + 1);
  for (int t = 0; t <= horizon; ++t) {
    a.reference.col(t).head(dims) = start + velocity * (t * dt);
    if (n == 2 * dims) a.reference.col(t).tail(dims) = velocity;
  }
}

}  // namespace turboadmm::detail
