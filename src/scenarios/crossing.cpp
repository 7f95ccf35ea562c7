// The crossing benchmark of the paper, with every default in CrossingOptions.
#include <algorithm>
#include <cmath>
#include <random>

#include "scenarios/agent_models.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/scenarios/crossing.hpp"

namespace turboadmm {

namespace {

using detail::symmetric_unit;

detail::IntegratorLimits limits_of(const CrossingOptions& o) {
  detail::IntegratorLimits l;
  l.dt = o.dt;
  l.position_bound = o.position_bound;
  l.velocity_bound = o.velocity_bound;
  l.input_bound = o.acceleration_bound;
  l.position_weight = o.position_weight;
  l.velocity_weight = o.velocity_weight;
  l.terminal_factor = o.terminal_factor;
  l.input_weight = o.input_weight;
  return l;
}

// Grow the circle for large N so that neighbours start at least 3 m apart.
// Neighbours 3 m apart along the circle (the paper's sizes keep their 8.5 m circle), and never
// closer than 1.05 d_safe after both are perturbed towards each other (chord, not arc): with a
// large d_safe the circle grows, else the start itself collides (the problem is infeasible).
double radius_for(int num_agents, const CrossingOptions& o) {
  const double arc_spacing = 3.0;
  double radius = std::max(o.circle_radius, arc_spacing * num_agents / (2.0 * M_PI));
  if (num_agents >= 2) {
    const double chord = 1.05 * o.d_safe + 2.0 * std::sqrt(2.0) * o.perturbation;
    radius = std::max(radius, chord / (2.0 * std::sin(M_PI / num_agents)));
  }
  return radius;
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
  // A grown circle must stay inside the workspace, else no trajectory is feasible (the start
  // is outside the box of x_1). Only N > 20 grows it this far: the paper's sizes are unchanged.
  detail::IntegratorLimits limits = limits_of(o);
  limits.position_bound = std::max(o.position_bound, radius + o.perturbation);
  for (int k = 0; k < num_agents; ++k) {
    AgentModel a = detail::double_integrator(2, limits);
    a.name = "agent" + std::to_string(k);
    const double angle = 2.0 * M_PI * k / num_agents;
    Eigen::Vector2d start(radius * std::cos(angle), radius * std::sin(angle));
    Eigen::Vector2d goal = -start;
    for (int c = 0; c < 2; ++c) start(c) += o.perturbation * symmetric_unit(rng);
    for (int c = 0; c < 2; ++c) goal(c) += o.perturbation * symmetric_unit(rng);
    detail::set_start_and_reference(a, start, goal, o.horizon, o.dt);
    p.agents.push_back(std::move(a));
  }
  p.pairs = all_pairs(num_agents);
  return p;
}

}  // namespace turboadmm
