#pragma once
// Separation between the samples (closed-loop MPC): two agents 3 m apart at t and at t + 1 can
// pass through each other in between at |v| = 2 m/s and dt = 1 s. The problem's constraints and
// every other measure look at the samples only.

#include "turboadmm/problem/problem.hpp"
#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm {

// The sampling time dt when the agent is the exact discretization of a double integrator in
// its positions (A = [I, dt·I; 0, I], B = [dt²/2·I; dt·I], C = [I, 0], to 1e-12 relative),
// else 0.
double double_integrator_dt(const AgentModel& agent);

struct BetweenSamples {
  // The least clearance (distance − pair distance); step = the interval's start t (between t
  // and t + 1); distance +inf without pairs.
  Separation closest;
  // Every agent is a double integrator: positions along the exact motion under the held input
  // (p + v τ + u τ²/2); otherwise the straight line between the sampled positions (an estimate).
  bool exact = false;
};

// Least clearance of the problem's pairs between consecutive samples of `trajectory` (n × (K+1)
// states, m × K inputs per agent, any K ≥ 1), at `subsamples` ≥ 1 evenly spaced points inside
// each interval (the samples themselves are min_separation's). Throws InvalidInputError on
// shapes that do not fit the problem or subsamples < 1.
BetweenSamples min_separation_between_samples(const Problem& problem, const Trajectory& trajectory,
                                              int subsamples = 10);

}  // namespace turboadmm
