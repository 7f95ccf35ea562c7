#pragma once
// The problem's own checks of a returned trajectory (internal to the SQP loop): a "solved"
// status is given only to a trajectory that passes them.

#include <string>

#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm::detail {

struct SolutionTolerances {
  double collision = 1e-6;  // absolute, metres: separation ≥ d_safe − collision
  double bound = 1e-4;      // relative, see failed_solution_check
  double dynamics = 1e-4;   // relative, see failed_solution_check
  bool between_samples = false;  // also collision-free between the samples (min_separation_between_samples)
};

// Empty when `trajectory` is collision-free at d_safe − collision, inside every box and on
// the dynamics; otherwise which check failed, by how much and where (agent, step, entry).
std::string failed_solution_check(const Problem& problem, const Trajectory& trajectory,
                                  const SolutionTolerances& tolerances);

// A rough upper estimate of the memory a solve of `problem` takes, in bytes, from its sizes
// alone (no validation needed, nothing allocated); see SqpSettings::memory_limit_bytes.
double estimated_solve_bytes(const Problem& problem);

}  // namespace turboadmm::detail
