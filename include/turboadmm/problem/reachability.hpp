#pragma once
// Where each agent can be at all: boxes around the positions C x_t reachable from x0 under the
// dynamics, the input box and the state box (interval arithmetic, a sound over-approximation).
// Two agents whose boxes at step t are farther apart than d cannot come within d at t in any
// feasible trajectory, whatever the solver does: the ADMM loop leaves such pair copies out of
// its consensus for the whole solve (docs/design.md §2.3). Unbounded boxes give unbounded
// intervals (nothing is proven then).

#include <vector>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm {

struct PositionBoxes {
  std::vector<Matrix> lower, upper;  // per agent, d_p × T: bounds on C x_t, column t − 1 for t = 1..T
};

// Expects a problem that passed validate(). Rounding is covered by widening every interval by
// 1e-9 relative (+1e-12 absolute) at each step.
PositionBoxes reachable_positions(const Problem& problem);

// The Euclidean distance between agent i's and agent j's boxes at step t (t = 1..T): a lower
// bound on ‖C x_i,t − C x_j,t‖ over all feasible trajectories (+inf never; 0 when they overlap).
double box_distance(const PositionBoxes& boxes, int i, int j, int t);

// Per pair e of problem.pairs, per step t = 1..T (index t − 1): 1 when the pair's two agents can
// come within (1 + `factor`)·d_e + `margin` of each other at that step (d_e: the pair's distance
// r_i + r_j), 0 when provably not.
std::vector<std::vector<unsigned char>> reachable_pair_steps(const Problem& problem, const PositionBoxes& boxes,
                                                             double margin, double factor);
// … into `reachable` (resized to fit; a caller's storage of the right shape is reused).
void reachable_pair_steps(const Problem& problem, const PositionBoxes& boxes, double margin, double factor,
                          std::vector<std::vector<unsigned char>>& reachable);

}  // namespace turboadmm
