#include "turboadmm/problem/parameters.hpp"

#include <string>

#include "problem/input_checks.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

std::string entry(const char* field, int agent) { return std::string("parameters.") + field + "[" + std::to_string(agent) + "]"; }

void require_count(size_t count, const Problem& p, const char* field) {
  if (count != 0 && count != static_cast<size_t>(p.num_agents()))
    throw InvalidInputError(std::string("parameters.") + field,
                            std::to_string(count) + " entries for " + std::to_string(p.num_agents()) +
                                " agents (one per agent, or none to keep every agent's)");
}

void check(const Problem& p, const ProblemParameters& q, double start_tolerance) {
  require_count(q.x0.size(), p, "x0");
  require_count(q.reference.size(), p, "reference");
  for (int i = 0; i < p.num_agents() && !q.x0.empty(); ++i) {
    const int n = p.agents[i].state_dim();
    if (q.x0[i].size() != n)
      throw InvalidInputError(entry("x0", i), "expected " + std::to_string(n) + " entries (the agent's states), got " +
                                                  std::to_string(q.x0[i].size()));
    detail::require_finite(q.x0[i], entry("x0", i));
  }
  for (int i = 0; i < p.num_agents() && !q.reference.empty(); ++i) {
    const Matrix& r = q.reference[i];
    const int n = p.agents[i].state_dim();
    if (r.rows() != n || r.cols() != p.horizon + 1)
      throw InvalidInputError(entry("reference", i), "expected " + std::to_string(p.horizon + 1) + " states of " +
                                                         std::to_string(n) + " (T+1 columns), got " +
                                                         std::to_string(r.cols()) + " of " + std::to_string(r.rows()));
    detail::require_finite(r, entry("reference", i));
  }
  if (q.x0.empty()) return;
  std::vector<const Vector*> x0;
  for (const Vector& v : q.x0) x0.push_back(&v);
  detail::require_start_separation(p, x0, [](int j) { return entry("x0", j); }, start_tolerance);
  detail::require_start_clear_of_obstacles(p, x0, [](int i) { return entry("x0", i); }, start_tolerance);
}

}  // namespace

ProblemParameters parameters_of(const Problem& problem) {
  ProblemParameters q;
  for (const AgentModel& a : problem.agents) {
    q.x0.push_back(a.x0);
    q.reference.push_back(a.reference);
  }
  return q;
}

void apply_parameters(Problem& problem, const ProblemParameters& parameters, double start_tolerance) {
  if (!(start_tolerance >= 0.0)) throw InvalidInputError("start_tolerance", "must be >= 0");
  check(problem, parameters, start_tolerance);  // before anything changes
  for (int i = 0; i < problem.num_agents(); ++i) {
    if (!parameters.x0.empty()) problem.agents[i].x0 = parameters.x0[i];
    if (!parameters.reference.empty()) problem.agents[i].reference = parameters.reference[i];
  }
}

Trajectory shift_trajectory(const Problem& problem, const Trajectory& trajectory) {
  const int N = problem.num_agents(), T = problem.horizon;
  if (static_cast<int>(trajectory.states.size()) != N || static_cast<int>(trajectory.inputs.size()) != N)
    throw InvalidInputError("trajectory", "expected " + std::to_string(N) + " agents, got " +
                                              std::to_string(trajectory.states.size()) + " states and " +
                                              std::to_string(trajectory.inputs.size()) + " inputs");
  Trajectory shifted;
  shifted.states.reserve(N);
  shifted.inputs.reserve(N);
  for (int i = 0; i < N; ++i) {
    const AgentModel& a = problem.agents[i];
    const Matrix &x = trajectory.states[i], &u = trajectory.inputs[i];
    if (x.rows() != a.state_dim() || x.cols() != T + 1 || u.rows() != a.input_dim() || u.cols() != T)
      throw InvalidInputError("trajectory[" + std::to_string(i) + "]",
                              "expected " + std::to_string(T + 1) + " states of " + std::to_string(a.state_dim()) +
                                  " and " + std::to_string(T) + " inputs of " + std::to_string(a.input_dim()));
    Matrix xs(x.rows(), T + 1), us(u.rows(), T);
    xs.leftCols(T) = x.rightCols(T);
    us.leftCols(T - 1) = u.rightCols(T - 1);
    us.col(T - 1) = u.col(T - 1);
    xs.col(T) = a.A * x.col(T) + a.B * us.col(T - 1);
    shifted.states.push_back(std::move(xs));
    shifted.inputs.push_back(std::move(us));
  }
  return shifted;
}

}  // namespace turboadmm
