#pragma once
// Built-in scenarios and scenario files (JSON).

#include <cstdint>
#include <string>

#include "turboadmm/problem.hpp"

namespace turboadmm {

// The paper's crossing benchmark (BENCHMARKS.md). Every default lives here, once.
struct CrossingOptions {
  int horizon = 20;
  double dt = 1.0;                 // s
  double d_safe = 2.0;             // m
  double circle_radius = 9.0;      // m; grown for large N so neighbours start ≥ 3 m apart
  double perturbation = 0.25;      // m, uniform per coordinate on starts and goals; 0: none
  double position_bound = 10.0;    // |p| ≤ 10 m per axis: the 20 m × 20 m workspace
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
Problem make_crossing(int num_agents, std::uint64_t seed = 0, const CrossingOptions& options = {});

// Scenario files. Format (see docs/scenario-format.md): {"format": "turboadmm-scenario",
// "version": 1, "horizon", "d_safe", "pairs": "all" | [[i, j], …], "agent_defaults": {…},
// "agents": [{"name", "A", "B", "C", "Q", "R", "Q_T", "x_min", "x_max", "u_min",
// "u_max", "x0", "reference"}, …]}. Matrices are arrays of rows; "inf"/"-inf" strings
// stand for infinite bounds. Any agent field may come from "agent_defaults".
// Readers throw ParseError naming the field and its line.
Problem read_scenario_json(const std::string& text, const std::string& source_name = "");
Problem read_scenario_file(const std::string& path);
std::string write_scenario_json(const Problem& problem, const std::string& name = "");
void write_scenario_file(const Problem& problem, const std::string& path,
                         const std::string& name = "");

}  // namespace turboadmm
