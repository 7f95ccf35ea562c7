#include "turboadmm/io/report.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace turboadmm {

namespace {

using nlohmann::json;

json columns_of(const Matrix& m) {
  json cols = json::array();
  for (Eigen::Index t = 0; t < m.cols(); ++t) {
    json col = json::array();
    for (Eigen::Index k = 0; k < m.rows(); ++k) col.push_back(m(k, t));
    cols.push_back(std::move(col));
  }
  return cols;
}

json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// Per agent: its name, radius (d_safe / 2 without one), states and inputs (arrays of per-step vectors).
json agent_trajectories(const Problem& problem, const Trajectory& t) {
  json agents = json::array();
  for (int i = 0; i < problem.num_agents(); ++i)
    agents.push_back({{"name", problem.agents[i].name},
                      {"radius", problem.radius(i)},
                      {"states", columns_of(t.states[i])},
                      {"inputs", columns_of(t.inputs[i])}});
  return agents;
}

json vector_json(const Vector& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// Shape, name, the parameters and (box, polytope) the vertices, one point each.
json obstacle_json(const Obstacle& o) {
  json out = {{"name", o.name}, {"shape", to_string(o.shape)}};
  switch (o.shape) {
    case ObstacleShape::Sphere:
      out["center"] = vector_json(o.center), out["radius"] = o.radius;
      return out;
    case ObstacleShape::Box: out["lower"] = vector_json(o.lower), out["upper"] = vector_json(o.upper); break;
    case ObstacleShape::Polytope:
      out["normals"] = json::array();
      for (Eigen::Index r = 0; r < o.normals.rows(); ++r) out["normals"].push_back(vector_json(o.normals.row(r).transpose()));
      out["offsets"] = vector_json(o.offsets);
      break;
  }
  out["vertices"] = columns_of(obstacle_vertices(o));
  return out;
}

json obstacles_json(const Problem& problem) {
  json out = json::array();
  for (const Obstacle& o : problem.obstacles) out.push_back(obstacle_json(o));
  return out;
}

// The agent, obstacle and step of the least clearance; null without obstacles or trajectory.
json obstacle_clearance_json(const Problem& problem, const Trajectory& t) {
  if (problem.obstacles.empty() || t.empty()) return nullptr;
  const ObstacleClearance c = min_obstacle_clearance(problem, t);
  return {{"clearance", finite_or_null(c.clearance)}, {"distance", finite_or_null(c.distance)},
          {"required", c.required}, {"agent", c.agent}, {"obstacle", c.obstacle}, {"step", c.step}};
}

json iteration_json(const SqpIterationInfo& it) {
  return {{"iteration", it.iteration},
          {"objective", it.objective},
          {"objective_change", finite_or_null(it.objective_change)},
          {"min_separation", finite_or_null(it.min_separation)},
          {"min_clearance", finite_or_null(it.min_clearance)},
          {"max_violation", it.max_violation},
          {"tie_breaks", it.tie_breaks},
          {"elastic_weight", finite_or_null(it.elastic_weight)},  // null: hard pair rows
          {"qp_status", to_string(it.qp.status)},
          {"qp_solver_status", it.qp.solver_status},
          {"qp_iterations", it.qp.iterations},
          {"qp_inner_iterations", it.qp.inner_iterations},
          {"qp_hotstart_fallbacks", it.qp.hotstart_fallbacks},
          {"qp_primal_residual", it.qp.primal_residual},
          {"qp_dual_residual", it.qp.dual_residual},
          {"qp_wall_time_s", it.qp_wall_time_s},
          {"qp_setup_time_s", it.qp.setup_time_s},
          {"qp_solve_time_s", it.qp.solve_time_s}};
}

}  // namespace

std::string result_to_json(const Problem& problem, const SqpResult& r, bool with_trajectories) {
  json j;
  j["status"] = to_string(r.status);
  j["message"] = r.message;
  j["solver"] = r.backend;
  j["num_agents"] = problem.num_agents();
  j["horizon"] = problem.horizon;
  j["d_safe"] = problem.d_safe;
  j["outer_loop"] = to_string(r.outer);
  j["sqp_iterations"] = r.iterations;  // outer iterations (ADMM loop: periods)
  j["solve_time_s"] = r.solve_time_s;
  j["setup_time_s"] = r.setup_time_s;
  j["qp_time_s"] = r.qp_time_s;
  j["objective"] = r.objective;
  j["min_separation"] = {{"distance", finite_or_null(r.min_separation.distance)},
                         {"agents", {r.min_separation.agent_i, r.min_separation.agent_j}},
                         {"step", r.min_separation.step},
                         {"required", r.min_separation.required},
                         {"clearance", finite_or_null(r.min_separation.clearance())}};
  j["obstacles"] = obstacles_json(problem);
  j["min_obstacle_clearance"] = obstacle_clearance_json(problem, r.trajectory);
  j["mean_terminal_error"] = r.mean_terminal_error;
  j["dynamics_residual"] = r.dynamics_residual;
  j["bound_violation"] = r.bound_violation;
  j["warnings"] = json::array();
  for (const Diagnostic& w : r.warnings) j["warnings"].push_back({{"field", w.field}, {"message", w.message}});
  j["history"] = json::array();
  for (const auto& it : r.history) j["history"].push_back(iteration_json(it));
  if (with_trajectories && !r.trajectory.empty()) j["trajectories"] = agent_trajectories(problem, r.trajectory);
  return j.dump(2);
}

std::string mpc_result_to_json(const Problem& problem, const MpcResult& r) {
  const MpcSummary& s = r.summary;
  json j;
  j["num_agents"] = problem.num_agents();
  j["horizon"] = problem.horizon;
  j["d_safe"] = problem.d_safe;
  j["summary"] = {{"steps", s.steps},
                  {"solved_steps", s.solved_steps},
                  {"fallbacks", s.fallbacks},
                  {"time_limited_steps", s.time_limited_steps},
                  {"interrupted", s.interrupted},
                  {"first_step_time_s", s.first_step_time_s},
                  {"median_step_time_s", s.median_step_time_s},
                  {"p99_step_time_s", s.p99_step_time_s},
                  {"max_step_time_s", s.max_step_time_s},
                  {"control_rate_hz", s.control_rate_hz},
                  {"collisions", s.collisions},
                  {"min_separation", finite_or_null(s.min_separation)},
                  {"min_clearance", finite_or_null(s.min_clearance)},
                  {"goals_reached", s.goals_reached},
                  {"collisions_between", s.collisions_between},
                  {"min_separation_between", finite_or_null(s.min_separation_between)},
                  {"min_clearance_between", finite_or_null(s.min_clearance_between)},
                  {"between_exact", s.between_exact}};
  j["steps"] = json::array();
  for (const MpcStepRecord& k : r.steps)
    j["steps"].push_back({{"step", k.step},
                          {"status", to_string(k.status)},
                          {"message", k.message},
                          {"fallback", k.fallback},
                          {"step_time_s", k.step_time_s},
                          {"outer_iterations", k.outer_iterations},
                          {"admm_iterations", k.admm_iterations},
                          {"min_separation", finite_or_null(k.min_separation)},
                          {"min_clearance", finite_or_null(k.min_clearance)},
                          {"between_min_separation", finite_or_null(k.between_min_separation)},
                          {"between_min_clearance", finite_or_null(k.between_min_clearance)},
                          {"plan_min_separation", finite_or_null(k.plan_min_separation)},
                          {"plan_min_clearance", finite_or_null(k.plan_min_clearance)}});
  j["obstacles"] = obstacles_json(problem);
  j["executed"] = agent_trajectories(problem, r.executed);
  return j.dump(2);
}

std::string history_table(const SqpResult& r) {
  std::ostringstream s;
  char line[256];
  std::snprintf(line, sizeof line, "%4s %14s %10s %10s %9s %8s %7s %8s %9s  %s\n", "iter", "objective", "rel.change",
                "min sep", "violation", "elastic", "qp it", "inner it", "qp ms", "qp status");
  s << line;
  for (const auto& it : r.history) {
    std::snprintf(line, sizeof line, "%4d %14.8g %10.3e %10.6f %9.2e %8.2g %7ld %8ld %9.2f  %s\n", it.iteration,
                  it.objective, it.objective_change, it.min_separation, it.max_violation, it.elastic_weight,
                  it.qp.iterations,
                  it.qp.inner_iterations, 1e3 * it.qp_wall_time_s, it.qp.solver_status.c_str());
    s << line;
  }
  return s.str();
}

// "obstacle clear.:  0.25 m (agent 3 to obstacle 1 'shelf-0-1' at t=7) clear"
std::string obstacle_clearance_line(const Problem& problem, const Trajectory& t) {
  const ObstacleClearance c = min_obstacle_clearance(problem, t);
  const std::string& name = problem.obstacles[static_cast<std::size_t>(c.obstacle)].name;
  std::ostringstream s;
  s << "obstacle clear.:  " << c.clearance << " m (agent " << c.agent << " to obstacle " << c.obstacle
    << (name.empty() ? "" : " '" + name + "'") << " at t=" << c.step << ", distance " << c.distance << " m) "
    << (c.clearance >= -1e-6 ? "clear" : "COLLISION") << "\n";
  return s.str();
}

std::string result_summary(const Problem& problem, const SqpResult& r) {
  std::ostringstream s;
  char line[256];
  const std::string obstacles =
      problem.obstacles.empty() ? "" : ", " + std::to_string(problem.obstacles.size()) + " obstacles";
  std::snprintf(line, sizeof line, "%d agents, horizon %d, d_safe %.3g m, %zu pairs%s, solver %s\n",
                problem.num_agents(), problem.horizon, problem.d_safe, problem.pairs.size(), obstacles.c_str(),
                r.backend.c_str());
  s << line << "status:           " << to_string(r.status) << " (" << r.message << ")\n";
  for (const Diagnostic& w : r.warnings) s << "warning:          " << w.to_string() << "\n";
  const bool admm_loop = r.outer == OuterLoop::Admm;
  std::snprintf(line, sizeof line,
                admm_loop ? "outer loop:       admm, %d re-linearization periods\n"
                            "solve time:       %.2f ms (setup %.2f ms, ADMM %.2f ms)\n"
                          : "SQP iterations:   %d\nsolve time:       %.2f ms (setup %.2f ms, QPs %.2f ms)\n",
                r.iterations, 1e3 * r.solve_time_s, 1e3 * r.setup_time_s, 1e3 * r.qp_time_s);
  s << line;
  std::snprintf(line, sizeof line, "objective:        %.8g\n", r.objective);
  s << line;
  const SqpTotals totals = iteration_totals(r);
  std::snprintf(line, sizeof line, admm_loop ? "ADMM iterations:  %ld" : "QP iterations:    %ld (all SQP iterations)",
                totals.qp_iterations);
  s << line;
  if (totals.inner_iterations > 0) s << ", qpOASES working-set iterations " << totals.inner_iterations;
  s << "\n";
  if (!r.trajectory.empty()) {
    const bool collision_free = r.min_separation.clearance() >= -1e-6;
    if (problem.has_radii())
      s << "min clearance:    " << r.min_separation.clearance() << " m (distance - the pair's radii)\n";
    std::snprintf(line, sizeof line,
                  "min separation:   %.6f m (agents %d-%d at t=%d) %s\n"
                  "terminal error:   %.4f m (mean over agents)\n"
                  "dynamics resid.:  %.2e   bound violation: %.2e\n",
                  r.min_separation.distance, r.min_separation.agent_i, r.min_separation.agent_j,
                  r.min_separation.step, collision_free ? "collision-free" : "COLLISION", r.mean_terminal_error,
                  r.dynamics_residual, r.bound_violation);
    s << line;
    if (!problem.obstacles.empty()) s << obstacle_clearance_line(problem, r.trajectory);
  }
  return s.str();
}

}  // namespace turboadmm
