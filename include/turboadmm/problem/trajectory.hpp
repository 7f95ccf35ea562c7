#pragma once
// Trajectories of all agents and the quality measures every solver is judged by.

#include <vector>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm {

struct Trajectory {
  std::vector<Matrix> states;  // per agent, n × (T+1); column 0 is x0
  std::vector<Matrix> inputs;  // per agent, m × T

  bool empty() const { return states.empty(); }
};

// The reference states (column 0 replaced by x0) and zero inputs: the SQP's
// default first linearization point.
Trajectory reference_trajectory(const Problem& problem);

// States obtained by simulating the dynamics from x0 with the given inputs.
Trajectory rollout(const Problem& problem, const std::vector<Matrix>& inputs);

// The problem's objective (with the ½ convention and all constants).
double objective(const Problem& problem, const Trajectory& trajectory);

// max |x_t+1 − A x_t − B u_t| and |x_0 − x0| over agents and steps.
double dynamics_residual(const Problem& problem, const Trajectory& trajectory);

// Largest amount by which any state or input leaves its box (0 when inside).
double bound_violation(const Problem& problem, const Trajectory& trajectory);

struct Separation {
  double distance = 0.0;  // m, +inf when the problem has no pairs
  int agent_i = -1;
  int agent_j = -1;
  int step = -1;
  double required = 0.0;  // the pair's distance r_i + r_j (d_safe without radii)
  // distance − required: ≥ 0 when the pair keeps its distance (+inf without pairs).
  double clearance() const { return distance - required; }
};

// The pair and step t = 0..T with the least clearance (without radii: the closest approach).
Separation min_separation(const Problem& problem, const Trajectory& trajectory);

// The agent, obstacle and step t = 0..T with the least clearance: signed distance − r_i.
struct ObstacleClearance {
  double clearance = 0.0;  // +inf without obstacles
  double distance = 0.0;   // that agent's signed distance to that obstacle (problem/obstacle.hpp)
  double required = 0.0;   // its radius r_i
  int agent = -1, obstacle = -1, step = -1;
};
ObstacleClearance min_obstacle_clearance(const Problem& problem, const Trajectory& trajectory);

// Mean over agents of ‖C x_T − C r_T‖ (distance of the final position to the goal).
double mean_terminal_error(const Problem& problem, const Trajectory& trajectory);

}  // namespace turboadmm
