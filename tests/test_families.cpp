// Scenario families: every generator yields valid problems that the rest witness proves
// feasible, deterministically from the seed, and refuses what it cannot place.
#include <set>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

class EveryFamily : public ::testing::TestWithParam<ScenarioFamily> {};

TEST_P(EveryFamily, YieldsValidFeasibleScenarios) {
  for (int n : {2, 3, 5, 9, 16, 30})
    for (std::uint64_t seed : {0u, 1u, 7u}) {
      const Problem p = make_scenario(GetParam(), n, seed);
      SCOPED_TRACE(std::string(to_string(GetParam())) + " N=" + std::to_string(n) + " seed=" + std::to_string(seed));
      ASSERT_EQ(p.num_agents(), n);
      EXPECT_NO_THROW(validate(p));
      EXPECT_EQ(rest_witness_failure(p), "");
      EXPECT_EQ(p.pairs.size(), static_cast<std::size_t>(n * (n - 1) / 2));
    }
}

TEST_P(EveryFamily, StaysFeasibleAcrossTheSweepsRanges) {
  // The sweep's ranges: d_safe 0.5–3, T 10–40, density 0.5–2 (crossing: none). Found by the
  // sweep: crossing at N ≥ 18 with d_safe ≥ 2.6 started neighbours closer than d_safe.
  for (int n : {2, 8, 18, 24, 30})
    for (double d_safe : {0.5, 2.6, 3.0})
      for (double density : {0.5, 2.0}) {
        FamilyOptions o;
        o.d_safe = d_safe;
        o.density = density;
        o.horizon = n % 2 ? 10 : 40;
        for (std::uint64_t seed : {0u, 3u}) {
          SCOPED_TRACE(std::string(to_string(GetParam())) + " N=" + std::to_string(n) + " d_safe=" +
                       std::to_string(d_safe) + " density=" + std::to_string(density));
          Problem p;
          try {
            p = make_scenario(GetParam(), n, seed, o);
          } catch (const InvalidInputError& e) {  // too dense to place: said so, never a bad scenario
            EXPECT_NE(std::string(e.what()).find("place"), std::string::npos) << e.what();
            continue;
          }
          EXPECT_EQ(rest_witness_failure(p), "");
        }
      }
}

TEST_P(EveryFamily, IsDeterministicInTheSeed) {
  const Problem a = make_scenario(GetParam(), 6, 3), b = make_scenario(GetParam(), 6, 3);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(a.agents[i].x0, b.agents[i].x0);
    EXPECT_EQ(a.agents[i].reference, b.agents[i].reference);
  }
  // A written scenario reads back to the same problem.
  const Problem back = read_scenario_json(write_scenario_json(a));
  for (int i = 0; i < 6; ++i) EXPECT_EQ(back.agents[i].A, a.agents[i].A);
}

INSTANTIATE_TEST_SUITE_P(Families, EveryFamily,
                         ::testing::Values(ScenarioFamily::Crossing, ScenarioFamily::Swap, ScenarioFamily::Corridor,
                                           ScenarioFamily::Grid, ScenarioFamily::Random3d, ScenarioFamily::Hetero,
                                           ScenarioFamily::Swaps, ScenarioFamily::Swaps3d, ScenarioFamily::Warehouse),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(Families, ShapesAreWhatTheyPromise) {
  EXPECT_EQ(make_scenario(ScenarioFamily::Random3d, 4, 0).position_dim(), 3);
  EXPECT_EQ(make_scenario(ScenarioFamily::Swaps3d, 4, 0).position_dim(), 3);
  const Problem h = make_scenario(ScenarioFamily::Hetero, 30, 0);
  std::set<int> dims;
  for (const AgentModel& a : h.agents) dims.insert(a.state_dim());
  EXPECT_EQ(dims, (std::set<int>{2, 4}));  // single and double integrators
  // The corridor boxes y: every start inside, and the walls tighter than x.
  const Problem c = make_scenario(ScenarioFamily::Corridor, 10, 0);
  EXPECT_LT(c.agents[0].x_max(1), c.agents[0].x_max(0));
  // Grid goals mirror the starts through the centre.
  const Problem g = make_scenario(ScenarioFamily::Grid, 9, 0);
  for (const AgentModel& a : g.agents)
    EXPECT_TRUE(a.reference.col(g.horizon).head(2).isApprox(-a.x0.head(2)));
}

// swaps, swaps3d: pairs of neighbours trade places (each goal is the partner's start, the
// partner's goal this start), trips bounded whatever N, few agents left without a partner.
void expect_neighbours_trading_places(ScenarioFamily family, int dims) {
  for (const int n : {21, 200}) {
    const Problem p = make_scenario(family, n, 1);
    ASSERT_EQ(p.position_dim(), dims);
    int stays = 0;
    double longest = 0.0;
    for (int i = 0; i < n; ++i) {
      const Vector start = p.agents[i].x0.head(dims), goal = p.agents[i].reference.col(p.horizon).head(dims);
      longest = std::max(longest, (goal - start).norm());
      if ((goal - start).norm() < 1e-9) {
        ++stays;
        continue;
      }
      int partner = -1;
      for (int j = 0; j < n; ++j)
        if ((p.agents[j].x0.head(dims) - goal).norm() < 1e-9) partner = j;
      ASSERT_GE(partner, 0) << "agent " << i << "'s goal is nobody's start";
      EXPECT_LT((p.agents[partner].reference.col(p.horizon).head(dims) - start).norm(), 1e-9) << "agent " << i;
    }
    EXPECT_LE(longest, 2.0 * 3.0 * p.d_safe + 1e-12) << "N = " << n;
    EXPECT_LE(stays, n / 10 + 1) << "N = " << n;
  }
}

TEST(Families, SwapsArePairsOfNeighboursTradingPlaces) { expect_neighbours_trading_places(ScenarioFamily::Swaps, 2); }

TEST(Families, Swaps3dIsSwapsInThreeDimensions) {
  expect_neighbours_trading_places(ScenarioFamily::Swaps3d, 3);
  const AgentModel a = make_scenario(ScenarioFamily::Swaps3d, 5, 0).agents[0];
  EXPECT_EQ(a.state_dim(), 6);  // the 3-D double integrator: x = (p, v), u = a
  EXPECT_EQ(a.input_dim(), 3);
}

// Gap between two boxes along the axis that separates them most (0 when they overlap).
double box_gap(const Obstacle& a, const Obstacle& b) {
  const Vector gaps = (a.lower - b.upper).cwiseMax(b.lower - a.upper);
  return std::max(0.0, gaps.maxCoeff());
}

TEST(Families, WarehouseShelvesAisleWideAndTripsCrossTheFloor) {
  for (const int n : {2, 9, 30}) {
    FamilyOptions o;
    o.d_safe = 1.5;
    const Problem p = make_scenario(ScenarioFamily::Warehouse, n, 4, o);
    SCOPED_TRACE("N = " + std::to_string(n));
    EXPECT_NO_THROW(validate(p));  // every start clear of every shelf by its radius
    ASSERT_GE(p.obstacles.size(), 2u);
    EXPECT_EQ(p.obstacles.size() % 2, 0u);  // two columns of shelves
    double west = INFINITY, east = -INFINITY;  // the shelves' extent in x
    for (std::size_t k = 0; k < p.obstacles.size(); ++k) {
      const Obstacle& s = p.obstacles[k];
      ASSERT_EQ(s.shape, ObstacleShape::Box);
      EXPECT_DOUBLE_EQ(s.upper(0) - s.lower(0), 4.0 * o.d_safe);
      EXPECT_DOUBLE_EQ(s.upper(1) - s.lower(1), o.d_safe);
      west = std::min(west, s.lower(0)), east = std::max(east, s.upper(0));
      for (std::size_t j = 0; j < k; ++j)  // two agents abreast fit between any two shelves
        EXPECT_GE(box_gap(s, p.obstacles[j]), 2.0 * o.d_safe - 1e-12) << s.name << " / " << p.obstacles[j].name;
    }
    std::set<std::pair<double, double>> goals;
    for (const AgentModel& a : p.agents) {
      const Vector start = a.x0.head(2), goal = a.reference.col(p.horizon).head(2);
      EXPECT_TRUE(start(0) < west || start(0) > east) << "a start among the shelves: " << start.transpose();
      EXPECT_TRUE(goal(0) * start(0) < 0.0 && (goal(0) < west || goal(0) > east)) << "goal " << goal.transpose();
      goals.insert({goal(0), goal(1)});
    }
    EXPECT_EQ(goals.size(), static_cast<std::size_t>(n));  // no two robots share a goal
  }
  // Seeded: the same seed the same floor and robots, another seed other robots (same shelves).
  const Problem a = make_scenario(ScenarioFamily::Warehouse, 10, 1), b = make_scenario(ScenarioFamily::Warehouse, 10, 2);
  EXPECT_EQ(write_scenario_json(a), write_scenario_json(make_scenario(ScenarioFamily::Warehouse, 10, 1)));
  EXPECT_NE(a.agents[0].x0, b.agents[0].x0);
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t k = 0; k < a.obstacles.size(); ++k) EXPECT_EQ(a.obstacles[k].lower, b.obstacles[k].lower);
}

TEST(Families, TheWitnessCatchesAStartInAnObstacle) {
  Problem p = make_scenario(ScenarioFamily::Warehouse, 4, 0);
  const Obstacle& shelf = p.obstacles[0];
  p.agents[3].x0.head(2) = 0.5 * (shelf.lower + shelf.upper);
  EXPECT_NE(rest_witness_failure(p).find("agent 3 starts -"), std::string::npos) << rest_witness_failure(p);
  EXPECT_NE(rest_witness_failure(p).find("from obstacle 0, closer than its radius 1"), std::string::npos)
      << rest_witness_failure(p);
}

TEST(Families, TheWitnessCatchesInfeasibleStarts) {
  Problem p = make_scenario(ScenarioFamily::Swap, 3, 0);
  p.agents[1].x0.head(2) = p.agents[0].x0.head(2);
  p.agents[1].x0(0) += 0.5 * p.d_safe;
  EXPECT_NE(rest_witness_failure(p).find("agents 0 and 1 start"), std::string::npos) << rest_witness_failure(p);
  Problem moving = make_scenario(ScenarioFamily::Swap, 3, 0);
  moving.agents[2].x0(2) = 1.0;  // a velocity: resting is no longer a trajectory
  EXPECT_NE(rest_witness_failure(moving).find("not at rest"), std::string::npos);
}

TEST(Families, BadRequestsAreInvalidInput) {
  test::expect_invalid([] { scenario_family_from_string("spiral"); }, "family", "known: crossing, swap");
  test::expect_invalid([] { make_scenario(ScenarioFamily::Swap, 1, 0); }, "num_agents", "[2, ");
  FamilyOptions dense;
  dense.density = 1e6;
  test::expect_invalid([&] { make_scenario(ScenarioFamily::Swap, 30, 0, dense); }, "density", "lower the density");
  FamilyOptions close;
  close.min_start_spacing = 0.9;
  test::expect_invalid([&] { make_scenario(ScenarioFamily::Grid, 4, 0, close); }, "min_start_spacing", ">= 1");
}

}  // namespace
}  // namespace turboadmm
