#pragma once
// What a control step changes, apart from what stays (closed-loop MPC): a problem's structure —
// dynamics, weights, boxes, horizon, pairs, d_safe — is fixed at a solver's setup(); its
// parameters — each agent's start x0 and reference — change with every step and reach the
// solver by update(), which keeps what the structure alone determines (qpOASES objects and
// their working sets, condensed Hessians and their inverses, Riccati recursions, the
// working-set maps' factorizations).

#include <vector>

#include "turboadmm/problem/problem.hpp"
#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm {

// Per agent, in the problem's agent order. An empty list leaves that field of every agent as it
// is; otherwise it has one entry per agent.
struct ProblemParameters {
  std::vector<Vector> x0;         // n_i each
  std::vector<Matrix> reference;  // n_i × (T+1) each
};

// Where a solve's dual variables start (the ADMM loop: the pair copies' scaled duals). The
// primal start is the solve's initial trajectory either way.
enum class DualStart {
  Zero,             // zero: the solve depends on its initial trajectory alone (the default)
  Previous,         // the last solve's final duals, as they are
  ShiftedPrevious,  // … one step earlier (column t ← t + 1, the last held): the receding-horizon
                    // step, with shift_trajectory's initial trajectory and shifted references
};

// Every agent's x0 and reference.
ProblemParameters parameters_of(const Problem& problem);

// Writes `parameters` into `problem` after checking them against it: sizes, finite entries,
// and starts at least d_safe − start_tolerance apart for every pair. Throws InvalidInputError
// naming the entry ("parameters.x0[3]: expected 4 entries, got 2", "parameters.x0[5]: infeasible
// start: …") and leaves `problem` unchanged then. The solvers' update() passes their
// SqpSettings::collision_tolerance: a plan they call solved may end that close, and the state it
// leads to must be a start the next control step accepts.
void apply_parameters(Problem& problem, const ProblemParameters& parameters, double start_tolerance = 0.0);

// The receding-horizon shift of a trajectory (n × (T+1) states, m × T inputs per agent): states
// and inputs one step earlier (column t ← column t + 1), the last input held and the last state
// x_T+1 = A x_T + B u_T−1, so a trajectory that follows the dynamics still does and starts at
// its old x_1. The usual warm start of the next control step's solve. Throws InvalidInputError
// when the trajectory's shape does not fit the problem.
Trajectory shift_trajectory(const Problem& problem, const Trajectory& trajectory);

}  // namespace turboadmm
