// The near-pair grid (src/problem/near_pairs.hpp) against brute force: it must never miss a
// pair within reach, in the cases built to break a grid (pairs straddling cell borders, a wall
// of agents, coincident agents, negative and huge coordinates, NaN), and min_separation through
// it must give the full scan's answer.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "problem/near_pairs.hpp"
#include "turboadmm/turboadmm.hpp"

namespace turboadmm::detail {
namespace {

Problem points_problem(int agents, int dp, int horizon) {
  Problem p;
  p.horizon = horizon;
  p.d_safe = 1.0;
  AgentModel a;
  a.C = Matrix::Identity(dp, dp);
  p.agents.assign(static_cast<size_t>(agents), a);
  p.pairs = all_pairs(agents);
  return p;
}

using Visits = std::map<std::tuple<int, int>, int>;  // (pair, step) → times visited

Visits grid_visits(const PairIndex& index, const std::vector<Matrix>& positions, double reach) {
  std::vector<const double*> columns;
  for (const Matrix& m : positions) columns.push_back(m.data());
  Visits visits;
  NearPairSearch search;
  search.for_each(index, columns, static_cast<int>(positions[0].rows()), static_cast<int>(positions[0].cols()), reach,
                  [&](int e, int s, double d2) {
                    ++visits[{e, s}];
                    EXPECT_FALSE(d2 < 0.0);  // NaN for NaN positions
                  });
  return visits;
}

// Every listed pair within reach at a step is visited exactly once there; nothing is visited twice.
void expect_complete(const Problem& p, const std::vector<Matrix>& positions, double reach) {
  const PairIndex index(p);
  const Visits visits = grid_visits(index, positions, reach);
  int within = 0;
  for (size_t e = 0; e < p.pairs.size(); ++e)
    for (Eigen::Index s = 0; s < positions[0].cols(); ++s) {
      const double d = (positions[p.pairs[e].i].col(s) - positions[p.pairs[e].j].col(s)).norm();
      const auto it = visits.find({static_cast<int>(e), static_cast<int>(s)});
      if (d < reach) {
        ++within;
        ASSERT_NE(it, visits.end()) << "pair " << p.pairs[e].i << "-" << p.pairs[e].j << " at step " << s << ", " << d
                                    << " apart (reach " << reach << ") was missed";
      }
      if (it != visits.end()) {
        EXPECT_EQ(it->second, 1) << "pair " << e << " step " << s << " visited twice";
      }
    }
  EXPECT_GT(within, 0) << "no pair within reach: the case tests nothing";
}

TEST(PairIndex, FindsEveryListedPairAndNoOther) {
  for (int n = 2; n <= 30; ++n) {  // all pairs in order: the closed form
    Problem p = points_problem(n, 2, 1);
    const PairIndex all(p);
    for (size_t e = 0; e < p.pairs.size(); ++e) {
      EXPECT_EQ(all.find(p.pairs[e].i, p.pairs[e].j), static_cast<int>(e));
      EXPECT_EQ(all.find(p.pairs[e].j, p.pairs[e].i), static_cast<int>(e));
    }
  }
  Problem p = points_problem(12, 2, 1);  // a subset, out of order
  p.pairs = {{3, 7}, {0, 11}, {3, 4}, {1, 2}, {3, 5}};
  const PairIndex some(p);
  for (size_t e = 0; e < p.pairs.size(); ++e) EXPECT_EQ(some.find(p.pairs[e].j, p.pairs[e].i), static_cast<int>(e));
  EXPECT_EQ(some.find(3, 6), -1);
  EXPECT_EQ(some.find(0, 1), -1);
  EXPECT_EQ(some.find(10, 11), -1);
}

TEST(NearPairSearch, RandomCrowdsIn1D2D3D) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-6.0, 6.0);
  for (int dp = 1; dp <= 3; ++dp)
    for (const double reach : {0.5, 2.0, 7.0}) {
      const Problem p = points_problem(60, dp, 5);
      std::vector<Matrix> positions(60, Matrix(dp, 5));
      for (Matrix& m : positions)
        for (Eigen::Index k = 0; k < m.size(); ++k) m(k) = unit(rng);
      SCOPED_TRACE("dp " + std::to_string(dp) + ", reach " + std::to_string(reach));
      expect_complete(p, positions, reach);
    }
}

TEST(NearPairSearch, PairsStraddlingCellBordersAndAWallOfAgents) {
  const double h = 2.0;
  const Problem p = points_problem(41, 2, 3);
  std::vector<Matrix> positions(41, Matrix(2, 3));
  for (int i = 0; i < 41; ++i) {
    // step 0: a wall along x, neighbours 0.999 h apart, every other one just across a border
    positions[i].col(0) << -20.0 + 0.999 * h * i, (i % 2 ? 1e-12 : -1e-12);
    // step 1: pairs at ±ε around the borders of negative cells (floor of −0.0…)
    positions[i].col(1) << (i % 2 ? -h * (i / 2) - 1e-13 : -h * (i / 2) + 1e-13), -h * 3;
    // step 2: everyone at one point (coincident: every pair within reach)
    positions[i].col(2) << 5.0, -5.0;
  }
  expect_complete(p, positions, h);
}

TEST(NearPairSearch, FastHeadOnAgentsAreFoundAtTheStepTheyMeet) {
  // Two agents closing 30 m per step pass each other between steps 3 and 4; at step 3 they are
  // 1 m apart: found there and nowhere else.
  const Problem p = points_problem(2, 2, 8);
  std::vector<Matrix> positions(2, Matrix(2, 8));
  for (int s = 0; s < 8; ++s) {
    positions[0].col(s) << -45.5 + 15.0 * s, 0.0;
    positions[1].col(s) << 45.5 - 15.0 * s, 0.0;
  }
  expect_complete(p, positions, 2.0);
}

TEST(NearPairSearch, HugeOrNonFiniteCoordinatesFallBackToEveryPair) {
  const Problem p = points_problem(5, 2, 2);
  std::vector<Matrix> positions(5, Matrix::Zero(2, 2));
  for (int i = 0; i < 5; ++i) positions[i].col(0) << 1e300 * (i - 2), 0.5 * i;  // cells beyond any integer
  positions[3].col(1) << std::numeric_limits<double>::quiet_NaN(), 0.0;
  for (int i = 0; i < 5; ++i)
    if (i != 3) positions[i].col(1) << 0.1 * i, 0.0;
  const Visits visits = grid_visits(PairIndex(p), positions, 1.0);
  for (int s = 0; s < 2; ++s)
    for (int e = 0; e < 10; ++e) EXPECT_EQ(visits.count({e, s}), 1u) << "pair " << e << " step " << s;
}

// The least clearance from the grid (min_separation's from kNearPairAgents agents on): the same
// pair, step, distance and requirement as a brute-force scan, with radii, a subset of pairs and
// ties; and min_separation itself on a crowd above the threshold.
TEST(NearPairSearch, LeastClearanceFromTheGridEqualsTheFullScan) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(-30.0, 30.0), size(0.2, 1.5);
  for (int trial = 0; trial < 20; ++trial) {
    Problem p = make_scenario(ScenarioFamily::Swaps, 48, static_cast<std::uint64_t>(trial));
    for (AgentModel& a : p.agents)
      if (trial % 2) a.radius = size(rng);
    if (trial % 3 == 0) p.pairs.erase(p.pairs.begin() + 5, p.pairs.begin() + 400);
    Trajectory t = reference_trajectory(p);
    for (Matrix& x : t.states)
      for (Eigen::Index s = 1; s < x.cols(); ++s) x.col(s).head(2) << unit(rng), unit(rng);
    if (trial == 4) t.states[7] = t.states[9];  // a tie: the same distance 0 at every step
    const int steps = p.horizon + 1;
    std::vector<Matrix> positions;
    std::vector<const double*> columns;
    for (int i = 0; i < p.num_agents(); ++i) positions.push_back(p.agents[i].C * t.states[i]);
    for (const Matrix& m : positions) columns.push_back(m.data());
    LeastClearance least;
    ASSERT_TRUE(least_clearance_near(p, PairIndex(p), columns, steps, p.max_pair_distance(), least));
    const AgentPair& found = p.pairs[static_cast<size_t>(least.pair)];
    const Separation grid{least.distance, found.i, found.j, least.step, least.required};
    Separation scan;
    scan.distance = std::numeric_limits<double>::infinity();
    for (const AgentPair& e : p.pairs) {
      double best = std::numeric_limits<double>::infinity();
      int step = -1;
      for (int s = 0; s <= p.horizon; ++s) {
        const double d = (p.agents[e.i].C * t.states[e.i].col(s) - p.agents[e.j].C * t.states[e.j].col(s)).norm();
        if (d < best) best = d, step = s;
      }
      if (best - p.pair_distance(e) < scan.clearance()) scan = {best, e.i, e.j, step, p.pair_distance(e)};
    }
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_EQ(grid.agent_i, scan.agent_i);
    EXPECT_EQ(grid.agent_j, scan.agent_j);
    EXPECT_EQ(grid.step, scan.step);
    EXPECT_NEAR(grid.distance, scan.distance, 1e-12);
    EXPECT_EQ(grid.required, scan.required);
  }
}

// Above the threshold min_separation takes the grid: a crowd of kNearPairAgents + 10 agents on
// random trajectories, against the brute-force scan.
TEST(NearPairSearch, MinSeparationAboveTheThresholdEqualsTheFullScan) {
  std::mt19937_64 rng(5);
  Problem p = make_scenario(ScenarioFamily::Swaps, kNearPairAgents + 10, 2);
  std::uniform_real_distribution<double> unit(-40.0, 40.0);
  Trajectory t = reference_trajectory(p);
  for (Matrix& x : t.states)
    for (Eigen::Index s = 1; s < x.cols(); ++s) x.col(s).head(2) << unit(rng), unit(rng);
  const Separation grid = min_separation(p, t);
  double least = std::numeric_limits<double>::infinity();
  int i = -1, j = -1;
  for (const AgentPair& e : p.pairs)
    for (int s = 0; s <= p.horizon; ++s) {
      const double d = (t.states[e.i].col(s) - t.states[e.j].col(s)).head(2).norm();
      if (d < least) least = d, i = e.i, j = e.j;
    }
  EXPECT_EQ(grid.agent_i, i);
  EXPECT_EQ(grid.agent_j, j);
  EXPECT_NEAR(grid.distance, least, 1e-12);
}

}  // namespace
}  // namespace turboadmm::detail

namespace turboadmm {
namespace {

// The ADMM loop at the threshold: its copy rules search the grid. Solved, and every pair keeps
// its distance at every step by a brute-force check of the trajectory.
TEST(NearPairLoop, TwoHundredAgentsSolveCollisionFreeByEveryPairsCheck) {
  const Problem p = make_scenario(ScenarioFamily::Swaps, detail::kNearPairAgents, 0);
  Solver solver("turbo:threads=1");
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  double least = std::numeric_limits<double>::infinity();
  for (const AgentPair& e : p.pairs)
    for (int s = 1; s <= p.horizon; ++s)
      least = std::min(least, (r.trajectory.states[e.i].col(s) - r.trajectory.states[e.j].col(s)).head(2).norm() -
                                  p.pair_distance(e));
  EXPECT_GE(least, -1e-6);
  EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-6);
  EXPECT_LE(bound_violation(p, r.trajectory), 1e-6);
  ASSERT_NE(solver.admm_loop_info(), nullptr);
  EXPECT_LT(solver.admm_loop_info()->active_copies, static_cast<long>(p.pairs.size()) * p.horizon / 50);  // 1.1 % here
}

}  // namespace
}  // namespace turboadmm
