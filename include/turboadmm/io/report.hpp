#pragma once
// Human- and machine-readable reports of a solve (used by the CLI and the benchmarks).

#include <string>

#include "turboadmm/mpc/mpc_simulation.hpp"
#include "turboadmm/sqp/sqp.hpp"

namespace turboadmm {

// JSON text: status, message, backend, iterations, times, objective, min separation
// (with the pair and step), the obstacles ({name, shape, its parameters, vertices of boxes
// and polytopes}) and the least obstacle clearance ({clearance, distance, required, agent,
// obstacle, step}; null without obstacles), mean terminal error, residuals, warnings
// ({field, message}), per-iteration history and,
// when `with_trajectories`, every agent's states and inputs (arrays of per-step vectors).
std::string result_to_json(const Problem& problem, const SqpResult& result, bool with_trajectories = true);

// A closed-loop MPC run (mpc/mpc_simulation.hpp) as JSON: the summary, one record per control
// step (status, fallback, step time, iterations, the plant's separation), the obstacles (as in
// result_to_json) and the plant's states and inputs per agent.
std::string mpc_result_to_json(const Problem& problem, const MpcResult& result);

// One line per SQP iteration: objective, change, min separation, violation, QP status and time.
std::string history_table(const SqpResult& result);

// A few readable lines for a terminal (with obstacles: the least clearance, agent, obstacle, step).
std::string result_summary(const Problem& problem, const SqpResult& result);

}  // namespace turboadmm
