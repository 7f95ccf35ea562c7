// Scenario families (families.hpp): random but feasible by construction, checked by the rest witness.
#include "turboadmm/scenarios/families.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "common/strings.hpp"
#include "scenarios/agent_models.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/scenarios/crossing.hpp"

namespace turboadmm {

namespace {

constexpr ScenarioFamily kFamilies[] = {ScenarioFamily::Crossing, ScenarioFamily::Swap,   ScenarioFamily::Corridor,
                                        ScenarioFamily::Grid,     ScenarioFamily::Random3d, ScenarioFamily::Hetero,
                                        ScenarioFamily::Swaps,    ScenarioFamily::Swaps3d,  ScenarioFamily::Warehouse};

using Points = std::vector<Vector>;

// Uniform points in the cube [-half, half]^dims, pairwise at least `spacing` apart.
Points scatter(int count, int dims, double half, double spacing, std::mt19937_64& rng) {
  Points points;
  for (int k = 0; k < count; ++k) {
    bool placed = false;
    for (int attempt = 0; attempt < 2000 && !placed; ++attempt) {
      Vector p(dims);
      for (int d = 0; d < dims; ++d) p(d) = half * detail::symmetric_unit(rng);
      placed = std::all_of(points.begin(), points.end(), [&](const Vector& q) { return (p - q).norm() >= spacing; });
      if (placed) points.push_back(p);
    }
    if (!placed)
      throw InvalidInputError("density", "cannot place " + std::to_string(count) + " agents " +
                                             std::to_string(spacing) + " m apart: lower the density");
  }
  return points;
}

// A random permutation (Fisher–Yates on the raw generator: portable).
Points permuted(Points points, std::mt19937_64& rng) {
  for (std::size_t k = points.size(); k > 1; --k) std::swap(points[k - 1], points[rng() % k]);
  return points;
}

// Side of the square (cube) holding `count` agents at the default density: (3 d_safe)^dims each.
double workspace_half(int count, int dims, const FamilyOptions& o) {
  const double cell = 3.0 * o.d_safe;
  return 0.5 * std::pow(count * std::pow(cell, dims) / o.density, 1.0 / dims);
}

detail::IntegratorLimits limits(const FamilyOptions& o, double position_bound) {
  detail::IntegratorLimits l;
  l.dt = o.dt;
  l.position_bound = position_bound;
  return l;
}

Problem assemble(std::vector<AgentModel> agents, const Points& starts, const Points& goals, const FamilyOptions& o) {
  Problem p;
  p.horizon = o.horizon;
  p.d_safe = o.d_safe;
  for (std::size_t k = 0; k < agents.size(); ++k) {
    agents[k].name = "agent" + std::to_string(k);
    detail::set_start_and_reference(agents[k], starts[k], goals[k], o.horizon, o.dt);
  }
  p.agents = std::move(agents);
  p.pairs = all_pairs(p.num_agents());
  return p;
}

Problem swap(int n, int dims, std::mt19937_64& rng, const FamilyOptions& o) {
  const double half = workspace_half(n, dims, o);
  const Points starts = scatter(n, dims, half, o.min_start_spacing * o.d_safe, rng);
  const std::vector<AgentModel> agents(n, detail::double_integrator(dims, limits(o, half + o.d_safe)));
  return assemble(agents, starts, permuted(starts, rng), o);
}

// Each agent, in a random order, matched with its nearest unmatched neighbour within
// `max_trip`; the two trade places (an agent left without one stays). Every trip is a head-on
// meeting of at most max_trip whatever N: the scale family (constant density, constant work per
// agent). Without the limit the last matches of the greedy order span the square.
Points neighbour_swaps(const Points& starts, double max_trip, std::mt19937_64& rng) {
  const int n = static_cast<int>(starts.size());
  std::vector<int> order(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) order[k] = k;
  for (int k = n; k > 1; --k) std::swap(order[k - 1], order[rng() % k]);
  Points goals = starts;
  std::vector<char> matched(static_cast<size_t>(n), 0);
  for (const int i : order) {
    if (matched[i]) continue;
    int best = -1;
    double best_distance = max_trip;
    for (int j = 0; j < n; ++j)
      if (j != i && !matched[j] && (starts[j] - starts[i]).norm() < best_distance)
        best = j, best_distance = (starts[j] - starts[i]).norm();
    if (best < 0) continue;  // no partner near enough: i stays
    matched[i] = matched[best] = 1;
    goals[i] = starts[best], goals[best] = starts[i];
  }
  return goals;
}

// swaps (2-D) and swaps3d: random starts, neighbours trading places.
Problem swaps(int n, int dims, std::mt19937_64& rng, const FamilyOptions& o) {
  const double half = workspace_half(n, dims, o);
  const Points starts = scatter(n, dims, half, o.min_start_spacing * o.d_safe, rng);
  const std::vector<AgentModel> agents(n, detail::double_integrator(dims, limits(o, half + o.d_safe)));
  // Of the starts, typically: (3 d_safe)^dims of room per agent at density 1.
  const double spacing = 3.0 * o.d_safe / (dims == 2 ? std::sqrt(o.density) : std::cbrt(o.density));
  return assemble(agents, starts, neighbour_swaps(starts, 2.0 * spacing, rng), o);
}

// The warehouse floor: two columns of shelves, `rows` deep, long in x; aisles between them.
struct ShelfGrid {
  int rows = 1, columns = 2;
  double length = 0.0, width = 0.0, aisle = 0.0;  // m
  double half_x() const { return 0.5 * (columns * length + (columns - 1) * aisle); }
  double half_y() const { return 0.5 * (rows * width + (rows - 1) * aisle); }
};

// As many rows of shelves as fit into `height`, every aisle 2.5 d_safe: two agents abreast.
ShelfGrid shelf_grid(double height, const FamilyOptions& o) {
  ShelfGrid g;
  g.length = 4.0 * o.d_safe, g.width = o.d_safe, g.aisle = 2.5 * o.d_safe;
  g.rows = std::max(1, static_cast<int>((height + g.aisle) / (g.width + g.aisle)));
  return g;
}

std::vector<Obstacle> shelves(const ShelfGrid& g) {
  std::vector<Obstacle> out;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.columns; ++c) {
      const Eigen::Vector2d lower(-g.half_x() + c * (g.length + g.aisle), -g.half_y() + r * (g.width + g.aisle));
      out.push_back(Obstacle::box(lower, lower + Eigen::Vector2d(g.length, g.width),
                                  "shelf-" + std::to_string(r) + "-" + std::to_string(c)));
    }
  return out;
}

// Robots in two columns on the west and east edges of a grid of shelves (k even: west), each
// heading for a slot on the other edge (a seeded permutation per side): every trip crosses the
// shelves through the aisles.
Problem warehouse(int n, std::mt19937_64& rng, const FamilyOptions& o) {
  const double spacing = std::max(o.min_start_spacing, 1.5 / std::sqrt(o.density)) * o.d_safe;
  const int per_side = (n + 1) / 2;
  const double height = per_side * spacing;
  const ShelfGrid grid = shelf_grid(height, o);
  const double edge = grid.half_x() + 1.5 * o.d_safe;  // the columns: 1.5 d_safe from the shelves
  const double jitter = 0.5 * (spacing - o.min_start_spacing * o.d_safe);  // in y: keeps starts spacing-safe
  std::vector<int> slots[2];
  for (std::vector<int>& side : slots) {
    for (int k = 0; k < per_side; ++k) side.push_back(k);
    for (int k = per_side; k > 1; --k) std::swap(side[k - 1], side[rng() % k]);
  }
  const auto slot_y = [&](int slot) { return -0.5 * height + (slot + 0.5) * spacing; };
  Points starts, goals;
  for (int k = 0; k < n; ++k) {
    const int side = k % 2, slot = k / 2;
    const double x = side ? edge : -edge;
    // x jitter ≤ d_safe / 2: a start stays d_safe from the shelves, more than its radius.
    starts.push_back(Vector(Eigen::Vector2d(x + 0.5 * o.d_safe * detail::symmetric_unit(rng),
                                            slot_y(slot) + jitter * detail::symmetric_unit(rng))));
    goals.push_back(Vector(Eigen::Vector2d(-x, slot_y(slots[side][static_cast<std::size_t>(slot)]))));
  }
  AgentModel a = detail::double_integrator(2, limits(o, edge + o.d_safe));
  a.x_max(1) = 0.5 * std::max(height, 2.0 * grid.half_y()) + o.d_safe;  // the floor's north and south walls
  a.x_min(1) = -a.x_max(1);
  Problem p = assemble(std::vector<AgentModel>(n, a), starts, goals, o);
  p.obstacles = shelves(grid);
  return p;
}

Problem hetero(int n, std::mt19937_64& rng, const FamilyOptions& o) {
  const double half = workspace_half(n, 2, o);
  const Points starts = scatter(n, 2, half, o.min_start_spacing * o.d_safe, rng);
  std::vector<AgentModel> agents;
  for (int k = 0; k < n; ++k) {
    detail::IntegratorLimits l = limits(o, half + o.d_safe);
    switch (rng() % 3) {
      case 0: agents.push_back(detail::double_integrator(2, l)); break;
      case 1:  // a slower, heavier robot that cares more about its track
        l.velocity_bound = 1.5, l.input_bound = 0.5, l.position_weight = 2.0, l.input_weight = 0.5;
        agents.push_back(detail::double_integrator(2, l));
        break;
      default:  // velocity-controlled
        l.velocity_bound = 1.5;
        agents.push_back(detail::single_integrator(2, l));
    }
  }
  return assemble(agents, starts, permuted(starts, rng), o);
}

// Two groups in columns at either end of a corridor |y| ≤ width/2, each heading for the other end.
Problem corridor(int n, std::mt19937_64& rng, const FamilyOptions& o) {
  const double spacing = std::max(o.min_start_spacing, 1.5 / std::sqrt(o.density)) * o.d_safe;
  const int rows = std::max(2, static_cast<int>(std::ceil(std::sqrt(n / 2.0))));
  const double width = (rows - 1) * spacing + o.d_safe;
  const double gap = 4.0 * o.d_safe;  // between the groups' front columns
  const double jitter = 0.5 * (spacing - o.min_start_spacing * o.d_safe);  // keeps starts spacing-safe
  Points starts, goals;
  for (int k = 0; k < n; ++k) {
    const int side = k % 2, slot = k / 2;  // alternate groups: sizes differ by at most one
    const double depth = 0.5 * gap + (slot / rows) * spacing;
    Vector p(2);
    p << (side ? depth : -depth) + jitter * detail::symmetric_unit(rng),
        -0.5 * width + 0.5 * o.d_safe + (slot % rows) * spacing + jitter * detail::symmetric_unit(rng);
    starts.push_back(p);
    goals.push_back(Vector(Eigen::Vector2d(-p(0), p(1))));
  }
  double reach = 0.0;
  for (const Vector& p : starts) reach = std::max(reach, std::abs(p(0)));
  AgentModel a = detail::double_integrator(2, limits(o, reach + o.d_safe));
  a.x_max(1) = 0.5 * width + 0.5 * o.d_safe;  // the corridor's walls
  a.x_min(1) = -a.x_max(1);
  return assemble(std::vector<AgentModel>(n, a), starts, goals, o);
}

// A formation on a grid; every agent heads for the cell mirrored through the centre.
Problem grid(int n, std::mt19937_64& rng, const FamilyOptions& o) {
  const double spacing = std::max(o.min_start_spacing, 1.5 / std::sqrt(o.density)) * o.d_safe;
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const double jitter = 0.5 * (spacing - o.min_start_spacing * o.d_safe);
  Points starts, goals;
  for (int k = 0; k < n; ++k) {
    Vector p(2);
    p << (k % side - 0.5 * (side - 1)) * spacing + jitter * detail::symmetric_unit(rng),
        (k / side - 0.5 * (side - 1)) * spacing + jitter * detail::symmetric_unit(rng);
    starts.push_back(p);
    goals.push_back(-p);
  }
  const double half = 0.5 * (side - 1) * spacing + spacing;
  return assemble(std::vector<AgentModel>(n, detail::double_integrator(2, limits(o, half + o.d_safe))), starts, goals, o);
}

}  // namespace

const char* to_string(ScenarioFamily family) {
  switch (family) {
    case ScenarioFamily::Crossing: return "crossing";
    case ScenarioFamily::Swap: return "swap";
    case ScenarioFamily::Corridor: return "corridor";
    case ScenarioFamily::Grid: return "grid";
    case ScenarioFamily::Random3d: return "random3d";
    case ScenarioFamily::Hetero: return "hetero";
    case ScenarioFamily::Swaps: return "swaps";
    case ScenarioFamily::Swaps3d: return "swaps3d";
    case ScenarioFamily::Warehouse: return "warehouse";
  }
  return "unknown";
}

std::vector<std::string> scenario_family_names() {
  std::vector<std::string> names;
  for (ScenarioFamily f : kFamilies) names.emplace_back(to_string(f));
  return names;
}

ScenarioFamily scenario_family_from_string(const std::string& name) {
  for (ScenarioFamily f : kFamilies)
    if (name == to_string(f)) return f;
  throw InvalidInputError("family", "unknown scenario family '" + name + "' (known: " +
                                        detail::join(scenario_family_names()) + ")");
}

void FamilyOptions::validate() const {
  if (horizon < 1) throw InvalidInputError("horizon", "must be >= 1");
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InvalidInputError("dt", "must be finite and > 0");
  if (!(d_safe > 0.0) || !std::isfinite(d_safe)) throw InvalidInputError("d_safe", "must be finite and > 0");
  if (!(density > 0.0) || !std::isfinite(density)) throw InvalidInputError("density", "must be finite and > 0");
  if (!(min_start_spacing >= 1.0) || !std::isfinite(min_start_spacing))
    throw InvalidInputError("min_start_spacing", "must be finite and >= 1 (starts closer than d_safe are infeasible)");
}

Problem make_scenario(ScenarioFamily family, int num_agents, std::uint64_t seed, const FamilyOptions& o) {
  o.validate();
  if (family == ScenarioFamily::Crossing) {
    CrossingOptions c;
    c.horizon = o.horizon, c.dt = o.dt, c.d_safe = o.d_safe;
    return make_crossing(num_agents, seed, c);
  }
  if (num_agents < 2 || num_agents > kMaxAgents)
    throw InvalidInputError("num_agents", "must be in [2, " + std::to_string(kMaxAgents) + "], got " +
                                              std::to_string(num_agents));
  std::mt19937_64 rng(seed);
  switch (family) {
    case ScenarioFamily::Swap: return swap(num_agents, 2, rng, o);
    case ScenarioFamily::Random3d: return swap(num_agents, 3, rng, o);
    case ScenarioFamily::Hetero: return hetero(num_agents, rng, o);
    case ScenarioFamily::Swaps: return swaps(num_agents, 2, rng, o);
    case ScenarioFamily::Swaps3d: return swaps(num_agents, 3, rng, o);
    case ScenarioFamily::Warehouse: return warehouse(num_agents, rng, o);
    case ScenarioFamily::Corridor: return corridor(num_agents, rng, o);
    case ScenarioFamily::Grid: return grid(num_agents, rng, o);
    case ScenarioFamily::Crossing: break;
  }
  throw InvalidInputError("family", "not a ScenarioFamily value");
}

Trajectory rest_trajectory(const Problem& problem) {
  Trajectory t;
  for (const AgentModel& a : problem.agents) {
    t.states.push_back(a.x0.replicate(1, problem.horizon + 1));
    t.inputs.push_back(Matrix::Zero(a.input_dim(), problem.horizon));
  }
  return t;
}

std::string rest_witness_failure(const Problem& problem) {
  const Trajectory rest = rest_trajectory(problem);
  std::ostringstream why;
  if (const double r = dynamics_residual(problem, rest); r > 1e-9) why << "not at rest: dynamics residual " << r << "; ";
  if (const double b = bound_violation(problem, rest); b > 0.0) why << "rest leaves the boxes by " << b << "; ";
  if (const Separation s = min_separation(problem, rest); s.distance < problem.d_safe)
    why << "agents " << s.agent_i << " and " << s.agent_j << " start " << s.distance << " m apart; ";
  if (const ObstacleClearance c = min_obstacle_clearance(problem, rest); c.clearance < 0.0)
    why << "agent " << c.agent << " starts " << c.distance << " m from obstacle " << c.obstacle << ", closer than its radius "
        << c.required << "; ";
  return why.str();
}

}  // namespace turboadmm
