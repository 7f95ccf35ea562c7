#pragma once
// min_separation (turboadmm/problem/trajectory.hpp) with its loop over the pairs on a
// LoopRunner's shares (internal): the ADMM loop's period ends run it on the thread team. The
// same result as the serial one on any runner.

#include "common/loop_runner.hpp"
#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm::detail {

Separation min_separation(const Problem& problem, const Trajectory& trajectory, LoopRunner& runner);

}  // namespace turboadmm::detail
