// Reachable position boxes (problem/reachability.hpp) and the copies the ADMM loop leaves out
// because of them. The boxes must contain every feasible trajectory (soundness, tried with
// random and extremal inputs), a pair that some feasible trajectory brings within d must never
// be marked unreachable (adversarial witnesses: head-on at the velocity limit, an agent that
// first moves away and turns back), and the loop that leaves copies out must still return a
// collision-free solution.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "test_helpers.hpp"
#include "turboadmm/turboadmm.hpp"

namespace turboadmm {
namespace {

constexpr double kDt = 1.0, kVelocity = 2.0, kAcceleration = 1.0, kWorkspace = 50.0;

// The exact discretization of the 2-D double integrator, x = (p, v), |v| ≤ 2, |a| ≤ 1.
AgentModel double_integrator(const Eigen::Vector2d& start, const Eigen::Vector2d& velocity, int horizon) {
  AgentModel a = test::double_integrator_2d(kDt);
  a.Q = Vector::Ones(4).asDiagonal();
  a.Q_T = 10.0 * a.Q;
  a.R = 0.1 * Matrix::Identity(2, 2);
  a.x_max = (Vector(4) << kWorkspace, kWorkspace, kVelocity, kVelocity).finished();
  a.x_min = -a.x_max;
  a.u_max = Vector::Constant(2, kAcceleration);
  a.u_min = -a.u_max;
  a.x0 = (Vector(4) << start, velocity).finished();
  a.reference = a.x0.replicate(1, horizon + 1);  // stay: the tests below choose their own goals
  return a;
}

Problem two_agents(const AgentModel& a, const AgentModel& b, int horizon, double d_safe) {
  Problem p;
  p.agents = {a, b};
  p.horizon = horizon;
  p.d_safe = d_safe;
  p.pairs = all_pairs(2);
  return p;
}

// An input policy: u_t from (t, own state, the other agent's state).
using Policy = std::function<Eigen::Vector2d(int, const Vector&, const Vector&)>;

// Rolls both agents out under their policies, the input clipped so that the velocity box holds
// at the next state (always possible: |a| ≤ 1 can stop any |v| ≤ 2 within the box); returns
// the positions, d_p × T per agent.
std::vector<Matrix> simulate(const Problem& p, const Policy& first, const Policy& second) {
  std::vector<Vector> x = {p.agents[0].x0, p.agents[1].x0};
  std::vector<Matrix> positions(2, Matrix(2, p.horizon));
  for (int t = 0; t < p.horizon; ++t) {
    std::vector<Vector> next(2);
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d u = (k == 0 ? first : second)(t, x[k], x[1 - k]);
      for (int c = 0; c < 2; ++c) {
        const double v = x[k][2 + c];
        u[c] = std::clamp(u[c], std::max(-kAcceleration, (-kVelocity - v) / kDt),
                          std::min(kAcceleration, (kVelocity - v) / kDt));
      }
      next[k] = p.agents[k].A * x[k] + p.agents[k].B * u;
    }
    x = next;
    for (int k = 0; k < 2; ++k) positions[k].col(t) = x[k].head(2);
  }
  return positions;
}

// Full acceleration towards the other agent's current position.
Eigen::Vector2d towards(int, const Vector& own, const Vector& other) {
  const Eigen::Vector2d gap = other.head(2) - own.head(2);
  return gap.norm() > 0 ? Eigen::Vector2d(kAcceleration * gap / gap.norm()) : Eigen::Vector2d::Zero();
}

// Every step where the witness trajectory comes within d must be reachable; returns how many
// steps it came within d (the witness must actually test something).
int expect_witness_covered(const Problem& p, const std::vector<Matrix>& witness, double d) {
  const PositionBoxes boxes = reachable_positions(p);
  const std::vector<std::vector<unsigned char>> reachable = reachable_pair_steps(p, boxes, d - p.d_safe, 0.0);
  int close = 0;
  for (int t = 1; t <= p.horizon; ++t) {
    const double distance = (witness[0].col(t - 1) - witness[1].col(t - 1)).norm();
    EXPECT_LE(box_distance(boxes, 0, 1, t), distance + 1e-9) << "step " << t;
    if (distance > d) continue;
    ++close;
    EXPECT_EQ(reachable[0][t - 1], 1) << "step " << t << ": the agents come " << distance << " apart";
  }
  return close;
}

TEST(Reachability, HeadOnAtTheVelocityLimitIsNeverSkipped) {
  const int T = 10;
  const double d = 1.0;
  // 12 m apart at rest: at full acceleration, then full speed, each covers 0.5, 2, 4, 6 m by
  // steps 1..4, so they are 11, 8, 4, 0 m apart: steps 1–3 provably out of reach, 4 on not.
  const Problem p = two_agents(double_integrator({0, 0}, {0, 0}, T), double_integrator({12, 0}, {0, 0}, T), T, d);
  const std::vector<Matrix> witness = simulate(p, towards, towards);
  EXPECT_NEAR((witness[0].col(3) - witness[1].col(3)).norm(), 0.0, 1e-12);  // they do meet at step 4
  EXPECT_GT(expect_witness_covered(p, witness, d), 0);
  const std::vector<std::vector<unsigned char>> reachable = reachable_pair_steps(p, reachable_positions(p), d - p.d_safe, 0.0);
  for (int t = 1; t <= 3; ++t) EXPECT_EQ(reachable[0][t - 1], 0) << "step " << t;  // the pruning prunes
  for (int t = 4; t <= T; ++t) EXPECT_EQ(reachable[0][t - 1], 1) << "step " << t;
}

TEST(Reachability, AnAgentThatTurnsBackIsNeverSkipped) {
  const int T = 16;
  const double d = 1.0;
  // The second agent starts 6 m away moving away at the velocity limit, brakes and comes back;
  // the first waits, then goes to meet it.
  const Problem p = two_agents(double_integrator({0, 0}, {0, 0}, T), double_integrator({6, 1}, {2, 0}, T), T, d);
  const Policy wait_then_go = [](int t, const Vector& own, const Vector& other) {
    return t < 6 ? Eigen::Vector2d(Eigen::Vector2d::Zero()) : towards(t, own, other);
  };
  const std::vector<Matrix> witness = simulate(p, wait_then_go, towards);
  EXPECT_GT(witness[1].row(0).maxCoeff(), 7.5);  // it did move away first (from x = 6)
  EXPECT_GT(expect_witness_covered(p, witness, d), 0);
}

TEST(Reachability, BoxesContainEveryFeasibleTrajectory) {
  const int T = 20;
  const Problem p = two_agents(double_integrator({0, 0}, {1.5, -2}, T), double_integrator({3, 4}, {-2, 0.5}, T), T, 1.0);
  const PositionBoxes boxes = reachable_positions(p);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-kAcceleration, kAcceleration);
  std::bernoulli_distribution coin(0.5);
  for (int trial = 0; trial < 500; ++trial) {
    // Half the trials bang-bang (the extremes), half uniform inputs; each re-chosen at random steps.
    const bool extreme = trial % 2 == 0;
    const Policy random_input = [&](int, const Vector&, const Vector&) {
      return extreme ? Eigen::Vector2d(coin(rng) ? kAcceleration : -kAcceleration, coin(rng) ? kAcceleration : -kAcceleration)
                     : Eigen::Vector2d(uniform(rng), uniform(rng));
    };
    const std::vector<Matrix> x = simulate(p, random_input, random_input);
    for (int k = 0; k < 2; ++k)
      for (int t = 0; t < T; ++t)
        for (int c = 0; c < 2; ++c) {
          ASSERT_GE(x[k](c, t), boxes.lower[k](c, t) - 1e-12) << "agent " << k << " step " << t + 1;
          ASSERT_LE(x[k](c, t), boxes.upper[k](c, t) + 1e-12) << "agent " << k << " step " << t + 1;
        }
  }
  // The boxes are not trivially wide: after one step from a known state, 0.5 m of reach per axis.
  EXPECT_NEAR(boxes.upper[0](0, 0) - boxes.lower[0](0, 0), 2 * 0.5 * kAcceleration * kDt * kDt, 1e-6);
}

TEST(Reachability, UnboundedBoxesProveNothing) {
  const int T = 5;
  AgentModel a = double_integrator({0, 0}, {0, 0}, T), b = double_integrator({100, 0}, {0, 0}, T);
  for (AgentModel* m : {&a, &b}) {
    m->u_max.setConstant(std::numeric_limits<double>::infinity());
    m->u_min = -m->u_max;
    m->x_max.setConstant(std::numeric_limits<double>::infinity());
    m->x_min = -m->x_max;
  }
  const Problem p = two_agents(a, b, T, 1.0);
  const std::vector<std::vector<unsigned char>> reachable = reachable_pair_steps(p, reachable_positions(p), 1.0 - p.d_safe, 0.0);
  for (int t = 0; t < T; ++t) EXPECT_EQ(reachable[0][t], 1);
  const PositionBoxes boxes = reachable_positions(p);
  EXPECT_FALSE(std::isnan(box_distance(boxes, 0, 1, 1)));
}

// The loop with the unreachable copies left out: a head-on swap at the velocity limit is still
// solved, collision-free by the problem's own check, at every step.
TEST(Reachability, TheLoopLeavesUnreachableCopiesOutAndStaysCollisionFree) {
  const int T = 20;
  AgentModel a = double_integrator({-15, 0}, {0, 0}, T), b = double_integrator({15, 0.05}, {0, 0}, T);
  for (int t = 0; t <= T; ++t) {  // references: swap places along the x axis at 1.5 m/s
    const double s = std::min(30.0, 1.5 * t);
    a.reference.col(t) << -15 + s, 0, s < 30 ? 1.5 : 0, 0;
    b.reference.col(t) << 15 - s, 0.05, s < 30 ? -1.5 : 0, 0;
  }
  const Problem p = two_agents(a, b, T, 2.0);
  NonconvexAdmmSolver solver(AdmmSettings{});
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_GT(solver.last_info().unreachable_copies, 0);
  EXPECT_GE(min_separation(p, r.trajectory).distance, p.d_safe - 1e-6);
  for (int t = 1; t <= T; ++t)
    EXPECT_GE((p.agents[0].C * r.trajectory.states[0].col(t) - p.agents[1].C * r.trajectory.states[1].col(t)).norm(),
              p.d_safe - 1e-6)
        << "step " << t;
}

}  // namespace
}  // namespace turboadmm
