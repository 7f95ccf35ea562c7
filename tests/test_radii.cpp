// Agent radii (problem.hpp): a pair keeps r_i + r_j, an agent without a radius d_safe / 2.
// Checked from the trajectories themselves (hand loops over pairs and steps), in every backend.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::expect_invalid;

// The crossing's four agents (antipodal on a 9 m circle, all meeting at the centre) with
// radii of three sizes: pairs keep 0.8 … 2.5 m where d_safe is 2.
Problem crossing_with_radii() {
  Problem p = make_crossing(4, 0);
  const double radii[] = {0.5, 1.5, 1.0, 0.3};
  for (int i = 0; i < 4; ++i) p.agents[i].radius = radii[i];
  return p;
}

// Per pair, its closest distance over t = 1..T, by hand.
std::vector<double> closest_per_pair(const Problem& p, const Trajectory& traj) {
  std::vector<double> closest;
  for (const AgentPair& e : p.pairs) {
    double d = INFINITY;
    for (int t = 1; t <= p.horizon; ++t)
      d = std::min(d, (p.agents[e.i].C * traj.states[e.i].col(t) - p.agents[e.j].C * traj.states[e.j].col(t)).norm());
    closest.push_back(d);
  }
  return closest;
}

TEST(Radii, PairDistanceIsTheSumOfRadiiWithHalfDsafeForAgentsWithout) {
  Problem p = make_crossing(3, 0);
  EXPECT_FALSE(p.has_radii());
  EXPECT_DOUBLE_EQ(p.pair_distance(0, 1), p.d_safe);
  EXPECT_DOUBLE_EQ(p.max_pair_distance(), p.d_safe);
  p.agents[0].radius = 0.25;
  p.agents[2].radius = 3.0;
  EXPECT_TRUE(p.has_radii());
  EXPECT_DOUBLE_EQ(p.pair_distance(0, 1), 0.25 + 0.5 * p.d_safe);
  EXPECT_DOUBLE_EQ(p.pair_distance(0, 2), 3.25);
  EXPECT_DOUBLE_EQ(p.pair_distance(1, 2), 3.0 + 0.5 * p.d_safe);
  EXPECT_DOUBLE_EQ(p.max_pair_distance(), 4.0);
}

TEST(Radii, ValidationNamesBadRadiiAndStartsCloserThanTheirSum) {
  Problem p = make_crossing(2, 0);
  p.agents[1].radius = -0.1;
  expect_invalid([&] { validate(p); }, "agents[1].radius", ">= 0");
  p.agents[1].radius = NAN;
  expect_invalid([&] { validate(p); }, "agents[1].radius", "finite");
  p.agents[0].radius = p.agents[1].radius = 0.0;
  expect_invalid([&] { validate(p); }, "pairs[0]", "radius 0");
  // Starts 18 m apart (the crossing's circle): radii summing past that make the start infeasible.
  p.agents[0].radius = 10.0;
  p.agents[1].radius = 9.0;
  expect_invalid([&] { validate(p); }, "agents[1].x0", "radii's sum 10 + 9 = 19");
  p.agents[1].radius = 7.0;
  EXPECT_NO_THROW(validate(p));
}

TEST(Radii, MinSeparationReportsTheLeastClearanceNotTheClosestPair) {
  Problem p = make_crossing(3, 0);
  Trajectory t = reference_trajectory(p);
  // Agent 0 at the origin; agent 1 3 m away (radii 1.5 + 1.5: clearance 0); agent 2 2 m away
  // (1.5 + 0.2: clearance 0.3). The closer pair is the safer one.
  const Eigen::Vector2d at[] = {{0, 0}, {3, 0}, {0, 2}};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k <= p.horizon; ++k) t.states[i].col(k).head(2) = at[i] + Eigen::Vector2d(0.1 * k, 0.0);
  p.agents[0].radius = p.agents[1].radius = 1.5;
  p.agents[2].radius = 0.2;
  const Separation s = min_separation(p, t);
  EXPECT_EQ(s.agent_i, 0);
  EXPECT_EQ(s.agent_j, 1);
  EXPECT_NEAR(s.distance, 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.required, 3.0);
  EXPECT_NEAR(s.clearance(), 0.0, 1e-12);
  p.agents[1].radius = 1.0;  // now the 2 m pair is the tighter one: 2 − 1.7 = 0.3 < 3 − 2.5 = 0.5
  EXPECT_EQ(min_separation(p, t).agent_j, 2);
  EXPECT_NEAR(min_separation(p, t).clearance(), 0.3, 1e-12);
}

class RadiiBackend : public ::testing::TestWithParam<const char*> {};

// Solved means every pair keeps its own distance (the big pair 1–2 at 2.5 m although
// d_safe is 2), and the small radii are used too: some pair passes closer than d_safe.
TEST_P(RadiiBackend, EveryPairKeepsItsOwnDistance) {
  const Problem p = crossing_with_radii();
  SqpSettings settings;
  const std::string spec = GetParam();
  if (spec == "turbo-sqp") settings.outer = OuterLoop::Sqp;
  Solver solver(spec == "turbo-sqp" ? "turbo" : spec, settings);
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  const std::vector<double> closest = closest_per_pair(p, r.trajectory);
  bool below_d_safe = false, big_pair_active = false;
  for (size_t e = 0; e < p.pairs.size(); ++e) {
    const double required = p.pair_distance(p.pairs[e]);
    EXPECT_GE(closest[e], required - 1e-6) << "pair " << p.pairs[e].i << "-" << p.pairs[e].j;
    below_d_safe = below_d_safe || closest[e] < p.d_safe - 0.1;
    if (required > p.d_safe) big_pair_active = big_pair_active || closest[e] < required + 1e-2;
  }
  EXPECT_TRUE(below_d_safe) << "no pair used its smaller radii";
  EXPECT_TRUE(big_pair_active) << "the 2.5 m pair never touched its distance: the test tests nothing";
  EXPECT_GE(r.min_separation.clearance(), -1e-6);
  EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, RadiiBackend,
                         ::testing::Values("turbo", "turbo-sqp", "hotstart", "base", "osqp", "hpipm", "proxqp",
                                           "piqp", "qpoases"),
                         [](const auto& info) {
                           std::string name = info.param;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

TEST(Radii, TheSolutionCheckJudgesEachPairByItsOwnDistance) {
  Problem p = crossing_with_radii();
  Solver solver("turbo");
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  // The same trajectory judged with agent 1 larger: the pair 1–2 now collides.
  Problem bigger = p;
  bigger.agents[1].radius = 2.5;
  const Separation s = min_separation(bigger, r.trajectory);
  EXPECT_LT(s.clearance(), -0.5);
  EXPECT_TRUE(s.agent_i == 1 || s.agent_j == 1);
}

TEST(Radii, ClosedLoopPlantKeepsEachPairsDistance) {
  const Problem p = crossing_with_radii();
  MpcSettings m;
  m.steps = 24;
  const MpcResult r = MpcSimulation("turbo", SqpSettings{}, m).run(p);
  EXPECT_EQ(r.summary.collisions, 0);
  EXPECT_GE(r.summary.min_clearance, -1e-6);
  double least = INFINITY;  // by hand over the executed plant
  for (size_t e = 0; e < p.pairs.size(); ++e) {
    const AgentPair& pair = p.pairs[e];
    for (int k = 0; k <= m.steps; ++k) {
      const double d = (p.agents[pair.i].C * r.executed.states[pair.i].col(k) -
                        p.agents[pair.j].C * r.executed.states[pair.j].col(k))
                           .norm();
      least = std::min(least, d - p.pair_distance(pair));
    }
  }
  EXPECT_GE(least, -1e-6);
  EXPECT_NEAR(r.summary.min_clearance, least, 1e-9);
}

}  // namespace
}  // namespace turboadmm
