// The crossing benchmark of the paper, with every default in CrossingOptions.
#include <cmath>
#include <random>

#include "turboadmm/errors.hpp"
#include "turboadmm/scenarios/crossing.hpp"

namespace turboadmm {

namespace {

// Uniform in [-1, 1) from the portable 64-bit Mersenne Twister (std::uniform_real_distribution
// is implementation-defined, so we map the raw bits ourselves).
double symmetric_unit(std::mt19937_64& rng) {
  const double unit = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return 2.0 * unit - 1.0;
}

AgentModel double_integrator_2d(const CrossingOptions& o) {
  AgentModel a;
  const double dt = o.dt;
  a.A = Matrix::Identity(4, 4);
  a.A(0, 2) = dt;
  a.A(1, 3) = dt;
  a.B = Matrix::Zero(4, 2);
  a.B(0, 0) = a.B(1, 1) = 0.5 * dt * dt;
  a.B(2, 0) = a.B(3, 1) = dt;
  a.C = Matrix::Zero(2, 4);
  a.C(0, 0) = a.C(1, 1) = 1.0;
  Vector q(4);
  q << o.position_weight, o.position_weight, o.velocity_weight, o.velocity_weight;
  a.Q = q.asDiagonal();
  a.Q_T = o.terminal_factor * a.Q;
  a.R = o.input_weight * Matrix::Identity(2, 2);
  a.x_max = Vector(4);
  a.x_max << o.position_bound, o.position_bound, o.velocity_bound, o.velocity_bound;
  a.x_min = -a.x_max;
  a.u_max = Vector::Constant(2, o.acceleration_bound);
  a.u_min = -a.u_max;
  return a;
}

// Grow the circle for large N so that neighbours start at least 3 m apart.
double radius_for(int num_agents, const CrossingOptions& o) {
  const double min_spacing = 3.0;
  return std::max(o.circle_radius, min_spacing * num_agents / (2.0 * M_PI));
}

}  // namespace

Problem make_crossing(int num_agents, std::uint64_t seed, const CrossingOptions& o) {
  if (num_agents < 1) throw InvalidInputError("num_agents", "must be >= 1, got " + std::to_string(num_agents));
  if (num_agents > kMaxAgents)
    throw InvalidInputError("num_agents", "at most " + std::to_string(kMaxAgents) + " agents, got " +
                                              std::to_string(num_agents));
  if (o.horizon < 1) throw InvalidInputError("horizon", "must be >= 1");
  if (!(o.dt > 0.0)) throw InvalidInputError("dt", "must be > 0");
  Problem p;
  p.horizon = o.horizon;
  p.d_safe = o.d_safe;
  std::mt19937_64 rng(seed);
  const double radius = radius_for(num_agents, o);
  const double duration = o.horizon * o.dt;
  for (int k = 0; k < num_agents; ++k) {
    AgentModel a = double_integrator_2d(o);
    a.name = "agent" + std::to_string(k);
    const double angle = 2.0 * M_PI * k / num_agents;
    Eigen::Vector2d start(radius * std::cos(angle), radius * std::sin(angle));
    Eigen::Vector2d goal = -start;
    for (int c = 0; c < 2; ++c) start(c) += o.perturbation * symmetric_unit(rng);
    for (int c = 0; c < 2; ++c) goal(c) += o.perturbation * symmetric_unit(rng);
    const Eigen::Vector2d velocity = (goal - start) / duration;
    a.x0 = Vector::Zero(4);
    a.x0.head(2) = start;  // at rest
    a.reference = Matrix(4, o.horizon + 1);
    for (int t = 0; t <= o.horizon; ++t) {
      a.reference.col(t).head(2) = start + velocity * (t * o.dt);
      a.reference.col(t).tail(2) = velocity;
    }
    p.agents.push_back(std::move(a));
  }
  p.pairs = all_pairs(num_agents);
  return p;
}

}  // namespace turboadmm
