#pragma once
// Built-in scenarios: the paper's crossing benchmark.

#include <cstdint>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm {

// The paper's crossing benchmark (docs/design.md §1.1). Every default lives here, once.
struct CrossingOptions {
  int horizon = 20;
  double dt = 1.0;                 // s
  double d_safe = 2.0;             // m
  double circle_radius = 9.0;      // m; grown for large N so neighbours start ≥ 3 m apart
  double perturbation = 0.25;      // m, uniform per coordinate on starts and goals; 0: none
  double position_bound = 10.0;    // |p| ≤ 10 m per axis: the 20 m × 20 m workspace (grown with the
                                   // circle for N > 20, so that every start is inside it)
  double velocity_bound = 2.0;     // |v| ≤ 2 m/s per axis
  double acceleration_bound = 1.0; // |a| ≤ 1 m/s² per axis
  double position_weight = 1.0;    // Q = diag(w_p, w_p, w_v, w_v)
  double velocity_weight = 0.1;
  double terminal_factor = 10.0;   // Q_T = terminal_factor · Q
  double input_weight = 0.1;       // R = w_u · I
};

// N agents on a circle (agent k at angle 2πk/N), goals antipodal, at rest at t = 0,
// references straight lines at constant velocity from start to goal over T·dt.
// Dynamics: exact discretization of the 2D double integrator, x = (px, py, vx, vy).
// `seed` drives the perturbation (a fixed 64-bit Mersenne Twister, portable).
// Throws InvalidInputError("num_agents") outside 1..kMaxAgents (problem.hpp).
Problem make_crossing(int num_agents, std::uint64_t seed = 0, const CrossingOptions& options = {});

}  // namespace turboadmm
