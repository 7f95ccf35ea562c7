#pragma once
// Scenario families of the kinds users bring, each feasible by construction: every agent
// starts at rest, at least d_safe from every other, inside its boxes, so "all agents stay at
// rest" is a feasible trajectory (rest_witness_failure() checks it from the problem).
//
//   crossing  the paper's benchmark (make_crossing)
//   swap      random starts in a square, goals a random permutation of the starts
//   corridor  two groups facing each other in a corridor (y boxed), each heading for the other's side
//   grid      a formation on a grid, every agent heading for the mirrored cell
//   random3d  3-D double integrators, random starts in a cube, goals permuted
//   hetero    swap with mixed agents: 2-D double integrators of different weights and limits,
//             and 2-D single integrators (x = p, u = v)
//   swaps     random starts in a square, neighbours matched in pairs that trade places: each
//             agent's trip is a few d_safe whatever N (the scale benchmark's family)
//   swaps3d   swaps in 3-D (3-D double integrators, random starts in a cube)
//   warehouse a floor with a grid of shelves (box obstacles) and aisles 2.5 d_safe wide; robots
//             in columns on the west and east edges, each heading for a slot on the other edge

#include <cstdint>
#include <string>
#include <vector>

#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm {

enum class ScenarioFamily { Crossing, Swap, Corridor, Grid, Random3d, Hetero, Swaps, Swaps3d, Warehouse };
const char* to_string(ScenarioFamily family);
ScenarioFamily scenario_family_from_string(const std::string& name);  // throws InvalidInputError
std::vector<std::string> scenario_family_names();

struct FamilyOptions {
  int horizon = 20;
  double dt = 1.0;       // s
  double d_safe = 2.0;   // m
  // Agents per area, relative to the default workspace (1): 2 halves the area per agent.
  // Starts are never closer than min_start_spacing · d_safe.
  double density = 1.0;
  double min_start_spacing = 1.05;
  void validate() const;  // throws InvalidInputError
};

// `num_agents` in 2..kMaxAgents (1 for crossing); `seed` drives every random choice
// (portable 64-bit Mersenne Twister). Throws InvalidInputError when the agents cannot be
// placed (density too high for min_start_spacing).
Problem make_scenario(ScenarioFamily family, int num_agents, std::uint64_t seed = 0,
                      const FamilyOptions& options = {});

// Every agent at x0 with zero input for the whole horizon.
Trajectory rest_trajectory(const Problem& problem);
// Empty when the rest trajectory satisfies the problem's dynamics, boxes, separation and
// obstacle clearance — a certificate that the problem is feasible; otherwise what fails.
std::string rest_witness_failure(const Problem& problem);

}  // namespace turboadmm
