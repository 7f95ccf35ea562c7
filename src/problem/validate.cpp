// Problem validation: every message names the agent and the field.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <set>
#include <sstream>
#include <utility>

#include "problem/input_checks.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/problem/problem.hpp"

namespace turboadmm {

std::vector<AgentPair> all_pairs(int num_agents) {
  if (num_agents > kMaxAgents)
    throw InvalidInputError("num_agents", "at most " + std::to_string(kMaxAgents) + " agents, got " +
                                              std::to_string(num_agents));
  std::vector<AgentPair> pairs;
  if (num_agents > 1) pairs.reserve(static_cast<std::size_t>(num_agents) * (num_agents - 1) / 2);
  for (int i = 0; i < num_agents; ++i)
    for (int j = i + 1; j < num_agents; ++j) pairs.push_back({i, j});
  return pairs;
}

namespace {

std::string agent_field(int agent, const char* field) {
  return "agents[" + std::to_string(agent) + "]." + field;
}

std::string shape(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

void require_shape(const Matrix& m, Eigen::Index rows, Eigen::Index cols, const std::string& field) {
  if (m.rows() != rows || m.cols() != cols)
    throw InvalidInputError(field, "expected " + shape(rows, cols) + ", got " + shape(m.rows(), m.cols()));
}

void require_size(const Vector& v, Eigen::Index size, const std::string& field) {
  if (v.size() != size)
    throw InvalidInputError(field, "expected " + std::to_string(size) + " entries, got " +
                                       std::to_string(v.size()));
}

double scale_of(const Matrix& m) { return std::max(1.0, m.cwiseAbs().maxCoeff()); }

void require_symmetric(const Matrix& m, const std::string& field, double tolerance) {
  const double asym = (m - m.transpose()).cwiseAbs().maxCoeff();
  if (asym > tolerance * scale_of(m))
    throw InvalidInputError(field, "not symmetric (max |M - M^T| = " + std::to_string(asym) + ")");
}

double min_eigenvalue(const Matrix& m) {
  Eigen::SelfAdjointEigenSolver<Matrix> eig(m, Eigen::EigenvaluesOnly);
  return eig.eigenvalues().minCoeff();
}

void require_psd(const Matrix& m, const std::string& field, double tolerance) {
  const double lambda = min_eigenvalue(m);
  if (lambda < -tolerance * scale_of(m))
    throw InvalidInputError(field, "not positive semidefinite (smallest eigenvalue " +
                                       std::to_string(lambda) + ")");
}

void require_pd(const Matrix& m, const std::string& field, double tolerance) {
  const double lambda = min_eigenvalue(m);
  if (!(lambda > tolerance * scale_of(m)))
    throw InvalidInputError(field, "not positive definite (smallest eigenvalue " +
                                       std::to_string(lambda) + ")");
}

void require_box(const Vector& lo, const Vector& hi, int agent, const char* lo_name, const char* hi_name) {
  for (Eigen::Index k = 0; k < lo.size(); ++k) {
    if (std::isnan(lo(k))) throw InvalidInputError(agent_field(agent, lo_name), "entry " + std::to_string(k) + " is NaN");
    if (std::isnan(hi(k))) throw InvalidInputError(agent_field(agent, hi_name), "entry " + std::to_string(k) + " is NaN");
    if (lo(k) == INFINITY) throw InvalidInputError(agent_field(agent, lo_name), "entry " + std::to_string(k) + " is +inf");
    if (hi(k) == -INFINITY) throw InvalidInputError(agent_field(agent, hi_name), "entry " + std::to_string(k) + " is -inf");
    if (lo(k) > hi(k)) {
      std::ostringstream s;
      s << "lower bound " << lo(k) << " > upper bound " << hi(k) << " at entry " << k;
      throw InvalidInputError(agent_field(agent, lo_name), s.str());
    }
  }
}

void validate_agent(const AgentModel& a, int k, int horizon, int position_dim, const ValidationOptions& opt) {
  const Eigen::Index n = a.A.rows(), m = a.B.cols();
  if (n < 1) throw InvalidInputError(agent_field(k, "A"), "empty state matrix");
  if (m < 1) throw InvalidInputError(agent_field(k, "B"), "no inputs (B has 0 columns)");
  if (n > kMaxStateDim)
    throw InvalidInputError(agent_field(k, "A"), std::to_string(n) + " states, at most " + std::to_string(kMaxStateDim));
  if (m > kMaxStateDim)
    throw InvalidInputError(agent_field(k, "B"), std::to_string(m) + " inputs, at most " + std::to_string(kMaxStateDim));
  require_shape(a.A, n, n, agent_field(k, "A"));
  require_shape(a.B, n, m, agent_field(k, "B"));
  require_shape(a.C, position_dim, n, agent_field(k, "C"));
  require_shape(a.Q, n, n, agent_field(k, "Q"));
  require_shape(a.R, m, m, agent_field(k, "R"));
  require_shape(a.Q_T, n, n, agent_field(k, "Q_T"));
  require_size(a.x_min, n, agent_field(k, "x_min"));
  require_size(a.x_max, n, agent_field(k, "x_max"));
  require_size(a.u_min, m, agent_field(k, "u_min"));
  require_size(a.u_max, m, agent_field(k, "u_max"));
  require_size(a.x0, n, agent_field(k, "x0"));
  require_shape(a.reference, n, Eigen::Index{horizon} + 1, agent_field(k, "reference"));

  const std::pair<const Matrix*, const char*> finite[] = {
      {&a.A, "A"}, {&a.B, "B"}, {&a.C, "C"}, {&a.Q, "Q"}, {&a.R, "R"}, {&a.Q_T, "Q_T"}, {&a.reference, "reference"}};
  for (const auto& [mat, name] : finite) detail::require_finite(*mat, agent_field(k, name));
  detail::require_finite(a.x0, agent_field(k, "x0"));

  require_symmetric(a.Q, agent_field(k, "Q"), opt.symmetry_tolerance);
  require_symmetric(a.R, agent_field(k, "R"), opt.symmetry_tolerance);
  require_symmetric(a.Q_T, agent_field(k, "Q_T"), opt.symmetry_tolerance);
  require_psd(a.Q, agent_field(k, "Q"), opt.psd_tolerance);
  require_psd(a.Q_T, agent_field(k, "Q_T"), opt.psd_tolerance);
  require_pd(a.R, agent_field(k, "R"), opt.pd_tolerance);
  require_box(a.x_min, a.x_max, k, "x_min", "x_max");
  require_box(a.u_min, a.u_max, k, "u_min", "u_max");
  if (a.radius && !(std::isfinite(*a.radius) && *a.radius >= 0.0))
    throw InvalidInputError(agent_field(k, "radius"), "must be finite and >= 0 m, got " + std::to_string(*a.radius));
}

void validate_pairs(const Problem& p) {
  std::set<std::pair<int, int>> seen;
  for (std::size_t e = 0; e < p.pairs.size(); ++e) {
    const auto& pair = p.pairs[e];
    const std::string field = "pairs[" + std::to_string(e) + "]";
    if (pair.i < 0 || pair.j >= p.num_agents() || pair.i >= pair.j)
      throw InvalidInputError(field, "needs 0 <= i < j < " + std::to_string(p.num_agents()) + ", got (" +
                                         std::to_string(pair.i) + ", " + std::to_string(pair.j) + ")");
    if (!seen.insert({pair.i, pair.j}).second)
      throw InvalidInputError(field, "duplicate pair (" + std::to_string(pair.i) + ", " + std::to_string(pair.j) + ")");
    if (!(p.pair_distance(pair) > 0.0))
      throw InvalidInputError(field, "agents " + std::to_string(pair.i) + " and " + std::to_string(pair.j) +
                                         " both have radius 0: a pair must keep a distance > 0");
  }
}

void validate_start_separation(const Problem& p) {
  std::vector<const Vector*> x0;
  for (const AgentModel& a : p.agents) x0.push_back(&a.x0);
  detail::require_start_separation(p, x0, [](int j) { return agent_field(j, "x0"); });
  detail::require_start_clear_of_obstacles(p, x0, [](int i) { return agent_field(i, "x0"); });
}

std::string obstacle_field(int k, const char* field) {
  return "obstacles[" + std::to_string(k) + "]." + field;
}

void require_finite_size(const Vector& v, int d, const std::string& field) {
  require_size(v, d, field);
  detail::require_finite(v, field);
}

void validate_polytope(const Obstacle& o, int k, int d) {
  const std::string field = obstacle_field(k, "normals");
  if (o.normals.cols() != d)
    throw InvalidInputError(field, "one row per face with " + std::to_string(d) + " entries (the position dimension), got " +
                                       shape(o.normals.rows(), o.normals.cols()));
  if (o.normals.rows() < d + 1 || o.normals.rows() > kMaxPolytopeFaces)
    throw InvalidInputError(field, "a bounded polytope in " + std::to_string(d) + "-D needs " + std::to_string(d + 1) +
                                       " to " + std::to_string(kMaxPolytopeFaces) + " faces, got " +
                                       std::to_string(o.normals.rows()));
  require_finite_size(o.offsets, static_cast<int>(o.normals.rows()), obstacle_field(k, "offsets"));
  detail::require_finite(o.normals, field);
  for (Eigen::Index r = 0; r < o.normals.rows(); ++r)
    if (!(o.normals.row(r).norm() > 0.0))
      throw InvalidInputError(field, "face " + std::to_string(r) + " has a zero normal");
  if (polytope_vertices(o.normals, o.offsets).cols() == 0)
    throw InvalidInputError(obstacle_field(k, "offsets"), "the polytope {p : A p <= b} is empty (no vertex)");
  if (!polytope_is_bounded(o.normals))
    throw InvalidInputError(field, "the polytope {p : A p <= b} is unbounded: its faces must enclose it");
}

void validate_obstacle(const Obstacle& o, int k, int d) {
  switch (o.shape) {
    case ObstacleShape::Sphere:
      require_finite_size(o.center, d, obstacle_field(k, "center"));
      if (!(std::isfinite(o.radius) && o.radius > 0.0))
        throw InvalidInputError(obstacle_field(k, "radius"), "must be finite and > 0 m, got " + std::to_string(o.radius));
      return;
    case ObstacleShape::Box:
      require_finite_size(o.lower, d, obstacle_field(k, "lower"));
      require_finite_size(o.upper, d, obstacle_field(k, "upper"));
      for (int r = 0; r < d; ++r)
        if (!(o.lower[r] < o.upper[r]))
          throw InvalidInputError(obstacle_field(k, "upper"), "entry " + std::to_string(r) + " (" +
                                                                  std::to_string(o.upper[r]) +
                                                                  ") must exceed lower's (" +
                                                                  std::to_string(o.lower[r]) + ")");
      return;
    case ObstacleShape::Polytope: validate_polytope(o, k, d); return;
  }
  throw InvalidInputError(obstacle_field(k, "shape"), "unknown shape");
}

}  // namespace

namespace detail {

void require_finite(const Matrix& m, const std::string& field) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!std::isfinite(m(r, c))) {
        std::ostringstream s;
        s << "entry (" << r << ", " << c << ") is " << m(r, c) << "; all entries must be finite";
        throw InvalidInputError(field, s.str());
      }
}

std::string obstacle_words(const Problem& p, int obstacle) {
  const std::string& name = p.obstacles[static_cast<std::size_t>(obstacle)].name;
  return "obstacle " + std::to_string(obstacle) + (name.empty() ? "" : " ('" + name + "')");
}

void require_start_clear_of_obstacles(const Problem& p, const std::vector<const Vector*>& x0,
                                      const std::function<std::string(int)>& x0_field, double tolerance) {
  for (int i = 0; i < p.num_agents(); ++i) {
    const Vector position = p.agents[i].C * *x0[i];
    for (int k = 0; k < static_cast<int>(p.obstacles.size()); ++k) {
      const double d = obstacle_distance(p.obstacles[k], position);
      if (d < p.radius(i) - tolerance) {
        std::ostringstream s;
        s << "infeasible start: agent " << i << " starts " << (d < 0 ? "inside " : "") << obstacle_words(p, k) << " ("
          << (d < 0 ? "depth " : "distance ") << std::abs(d) << " m), closer than its radius " << p.radius(i) << " m";
        throw InvalidInputError(x0_field(i), s.str());
      }
    }
  }
}

[[noreturn]] void throw_infeasible_start(const Problem& p, const AgentPair& pair, double distance,
                                         const std::string& field) {
  std::ostringstream s;
  s << "infeasible start: agents " << pair.i << " and " << pair.j << " start " << distance << " m apart, closer than "
    << pair_distance_words(p, pair);
  throw InvalidInputError(field, s.str());
}

std::string pair_distance_words(const Problem& p, const AgentPair& pair) {
  std::ostringstream s;
  const auto& ri = p.agents[static_cast<std::size_t>(pair.i)].radius;
  const auto& rj = p.agents[static_cast<std::size_t>(pair.j)].radius;
  if (!ri && !rj)
    s << "d_safe = " << p.d_safe;
  else
    s << "their radii's sum " << p.radius(pair.i) << " + " << p.radius(pair.j) << " = " << p.pair_distance(pair);
  return s.str();
}

}  // namespace detail

bool Problem::has_radii() const {
  for (const AgentModel& a : agents)
    if (a.radius) return true;
  return false;
}

double Problem::max_pair_distance() const {
  if (pairs.empty() || !has_radii()) return d_safe;
  double d = 0.0;
  for (const AgentPair& pair : pairs) d = std::max(d, pair_distance(pair));
  return d;
}

void validate(const Problem& p, const ValidationOptions& options) {
  if (p.agents.empty()) throw InvalidInputError("agents", "the problem has no agents");
  if (p.num_agents() > kMaxAgents)
    throw InvalidInputError("agents", std::to_string(p.num_agents()) + " agents, at most " + std::to_string(kMaxAgents));
  if (p.horizon < 1) throw InvalidInputError("horizon", "must be >= 1, got " + std::to_string(p.horizon));
  if (!std::isfinite(p.d_safe) || p.d_safe <= 0.0)
    throw InvalidInputError("d_safe", "must be finite and > 0, got " + std::to_string(p.d_safe));
  const int position_dim = p.position_dim();
  if (position_dim < 1) throw InvalidInputError(agent_field(0, "C"), "position selector has no rows");
  if (position_dim > 3)
    throw InvalidInputError(agent_field(0, "C"), "positions must be 1-, 2- or 3-dimensional (C has " +
                                                     std::to_string(position_dim) + " rows)");
  for (int k = 0; k < p.num_agents(); ++k) validate_agent(p.agents[k], k, p.horizon, position_dim, options);
  validate_pairs(p);
  for (int k = 0; k < static_cast<int>(p.obstacles.size()); ++k) validate_obstacle(p.obstacles[k], k, position_dim);
  validate_start_separation(p);
}

}  // namespace turboadmm
