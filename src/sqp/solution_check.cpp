#include "sqp/solution_check.hpp"

#include "problem/input_checks.hpp"
#include "turboadmm/problem/between_samples.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace turboadmm::detail {

namespace {

// Where an offence is: agent, step, field and entry (words only when it is reported).
struct Place {
  int agent = 0, step = 0;
  const char* field = "";
  Eigen::Index entry = 0;
};

Place at(int agent, int step, const char* field, Eigen::Index entry) { return {agent, step, field, entry}; }

// The worst offence of one check, as the ratio amount / tolerance (> 1 fails). Every entry of
// every agent is offered (each SQP iteration and period end): no strings until describe().
struct Worst {
  double ratio = 0.0;
  double amount = 0.0;
  double tolerance = 0.0;
  Place where;

  void offer(double amount_, double tolerance_, const Place& where_) {
    const double r = amount_ / tolerance_;
    if (r > ratio || std::isnan(amount_)) *this = {std::isnan(amount_) ? INFINITY : r, amount_, tolerance_, where_};
  }
  std::string place() const {
    return "agent " + std::to_string(where.agent) + ", step " + std::to_string(where.step) + ", " + where.field + "[" +
           std::to_string(where.entry) + "]";
  }
};

// Boxes: a value may leave its bound by tolerance·max(1, |bound|): relative to the bound as
// QP solvers' own feasibility tolerances are (eps_abs + eps_rel·|value|), absolute near 0.
void check_box(const Matrix& values, int first_col, const Vector& lo, const Vector& hi, int agent,
               const char* lo_name, const char* hi_name, double tolerance, Worst& worst) {
  for (Eigen::Index t = first_col; t < values.cols(); ++t)
    for (Eigen::Index k = 0; k < values.rows(); ++k) {
      const double v = values(k, t);
      if (std::isfinite(lo(k)) && !(v >= lo(k) - tolerance * std::max(1.0, std::abs(lo(k)))))
        worst.offer(lo(k) - v, tolerance * std::max(1.0, std::abs(lo(k))), at(agent, int(t), lo_name, k));
      if (std::isfinite(hi(k)) && !(v <= hi(k) + tolerance * std::max(1.0, std::abs(hi(k)))))
        worst.offer(v - hi(k), tolerance * std::max(1.0, std::abs(hi(k))), at(agent, int(t), hi_name, k));
    }
}

// Dynamics: entry k of x_t+1 − A x_t − B u_t may be tolerance·max(1, |x_t+1,k|, |(A x_t)_k|,
// |(B u_t)_k|): floating-point sums err relative to their terms, so a model with entries of
// 1e6 cannot be held to 1e-6 absolute, while a model of unit scale is.
void check_dynamics(const AgentModel& a, const Matrix& x, const Matrix& u, int agent, double tolerance,
                    Worst& worst) {
  for (Eigen::Index k = 0; k < x.rows(); ++k)
    worst.offer(std::abs(x(k, 0) - a.x0(k)), tolerance * std::max(1.0, std::abs(a.x0(k))), at(agent, 0, "x0", k));
  Vector ax(x.rows()), bu(x.rows());
  for (Eigen::Index t = 0; t + 1 < x.cols(); ++t) {
    ax.noalias() = a.A * x.col(t);
    bu.noalias() = a.B * u.col(t);
    for (Eigen::Index k = 0; k < x.rows(); ++k) {
      const double scale = std::max({1.0, std::abs(x(k, t + 1)), std::abs(ax(k)), std::abs(bu(k))});
      worst.offer(std::abs(x(k, t + 1) - ax(k) - bu(k)), tolerance * scale, at(agent, int(t + 1), "x", k));
    }
  }
}

std::string describe(const char* check, const Worst& w) {
  std::ostringstream s;
  s.precision(3);
  s << check << " " << w.amount << " > tolerance " << w.tolerance << " (" << w.place() << ")";
  return s.str();
}

}  // namespace

std::string failed_solution_check(const Problem& p, const Trajectory& traj, const SolutionTolerances& tol) {
  const Separation sep = min_separation(p, traj);
  if (!(sep.clearance() >= -tol.collision)) {
    std::ostringstream s;
    s.precision(6);
    s << "collision: agents " << sep.agent_i << " and " << sep.agent_j << " are " << sep.distance
      << " apart at step " << sep.step << ", below " << detail::pair_distance_words(p, {sep.agent_i, sep.agent_j})
      << " by " << -sep.clearance();
    return s.str();
  }
  const ObstacleClearance obstacle = min_obstacle_clearance(p, traj);
  if (!(obstacle.clearance >= -tol.collision)) {
    std::ostringstream s;
    s.precision(6);
    s << "obstacle: agent " << obstacle.agent << " is " << obstacle.distance << " m from "
      << detail::obstacle_words(p, obstacle.obstacle) << " at step " << obstacle.step << ", below its radius "
      << obstacle.required << " by " << -obstacle.clearance;
    return s.str();
  }
  if (tol.between_samples) {
    const BetweenSamples between = min_separation_between_samples(p, traj);
    const Separation& c = between.closest;
    if (!(c.clearance() >= -tol.collision)) {
      std::ostringstream s;
      s.precision(6);
      s << "collision between samples: agents " << c.agent_i << " and " << c.agent_j << " come " << c.distance
        << " apart between steps " << c.step << " and " << c.step + 1 << ", below "
        << detail::pair_distance_words(p, {c.agent_i, c.agent_j});
      return s.str();
    }
  }
  Worst bounds, dynamics;
  for (int i = 0; i < p.num_agents(); ++i) {
    const AgentModel& a = p.agents[i];
    check_box(traj.states[i], 1, a.x_min, a.x_max, i, "x_min", "x_max", tol.bound, bounds);  // x_0 is given
    check_box(traj.inputs[i], 0, a.u_min, a.u_max, i, "u_min", "u_max", tol.bound, bounds);
    check_dynamics(a, traj.states[i], traj.inputs[i], i, tol.dynamics, dynamics);
  }
  if (bounds.ratio > 1.0) return describe("bound violation", bounds);
  if (dynamics.ratio > 1.0) return describe("dynamics residual", dynamics);
  return "";
}

double estimated_solve_bytes(const Problem& p) {
  // Counted in doubles, as double to avoid overflow. Per pair and step: the linearized
  // constraint, ADMM's copies of both positions and their duals, the centralized QP's row
  // with its nonzeros (4 d_p + 8 ≈ 20 doubles; 32 leaves room for the backends' own copies).
  // Per agent: the dense condensed QP of qpOASES, (T·m)² Hessian and (T·n)×(T·m) constraint
  // blocks, a few times over, which dominates small problems.
  const double T = p.horizon, pairs = static_cast<double>(p.pairs.size());
  double doubles = 32.0 * pairs * (T + 1.0);
  // Per agent, obstacle and step: a linearized row (normal, offset) in the agent's QP and the
  // centralized one, with its condensed row of T·m entries.
  doubles += static_cast<double>(p.obstacles.size()) * p.agents.size() * T * (16.0 + 2.0 * T * 3.0);
  for (const AgentModel& a : p.agents) {
    const double n = static_cast<double>(a.A.rows()), m = static_cast<double>(a.B.cols());
    doubles += 4.0 * (T * m) * (T * (n + m)) + 16.0 * (T + 1.0) * (n + m) * (n + m);
  }
  return 8.0 * doubles;
}

}  // namespace turboadmm::detail
