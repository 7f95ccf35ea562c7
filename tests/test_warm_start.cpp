// The receding-horizon warm start past the shift (mpc/warm_start.hpp): free tails re-planned by
// each agent's own LQR, contacts kept, re-plans that collide undone — and, in the closed loop,
// far fewer ADMM iterations per control step than the shifted plan alone.
#include "test_helpers.hpp"

namespace turboadmm {
namespace {

double max_difference(const Matrix& a, const Matrix& b) { return (a - b).lpNorm<Eigen::Infinity>(); }

// The next control step of `p` after `plan`: x0 = plan's x_1, references one step on (the last
// held), the shifted plan. Returns the problem with those parameters.
Problem next_step(const Problem& p, const Trajectory& plan, Trajectory& shifted) {
  shifted = shift_trajectory(p, plan);
  Problem q = p;
  for (int i = 0; i < p.num_agents(); ++i) {
    q.agents[i].x0 = shifted.states[i].col(0);
    q.agents[i].reference.leftCols(p.horizon) = p.agents[i].reference.rightCols(p.horizon);
  }
  return q;
}

TEST(WarmStart, AnAgentAloneGetsItsOwnSolution) {
  // One agent: no pairs, so its whole plan is free; with no box active at the optimum, the LQR
  // re-plan is the QP's solution, here as OSQP finds it (an independent solver).
  Problem p = make_crossing(1, 3);
  Vector goal = p.agents[0].x0;  // a set-point 1.5 m away: no box active on the way
  goal.head(2) -= Eigen::Vector2d(1.0, 1.0);  // towards the centre: inside the position box
  p.agents[0].reference = goal.replicate(1, p.horizon + 1);
  const Trajectory replanned = replan_free_tails(p, rest_trajectory(p));
  Solver osqp("osqp:eps_abs=1e-9:eps_rel=1e-9");
  osqp.setup(p);
  const SqpResult r = osqp.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  const AgentModel& a = p.agents[0];
  ASSERT_LT(r.trajectory.inputs[0].cwiseAbs().maxCoeff(), 0.99 * a.u_max.maxCoeff());  // no input box active
  for (int k = 0; k < 4; ++k)  // nor a state box
    ASSERT_LT(r.trajectory.states[0].row(k).cwiseAbs().maxCoeff(), 0.99 * a.x_max[k]) << k;
  EXPECT_LT(max_difference(replanned.states[0], r.trajectory.states[0]), 1e-5);
  EXPECT_LT(max_difference(replanned.inputs[0], r.trajectory.inputs[0]), 1e-5);
  EXPECT_LT(dynamics_residual(p, replanned), 1e-12);
}

TEST(WarmStart, TailsAfterTheLastContactAreReplannedTheRestKept) {
  const Problem p0 = make_crossing(6, 1);
  Solver solver("turbo");
  solver.setup(p0);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  Trajectory shifted;
  const Problem p = next_step(p0, r.trajectory, shifted);
  const double contact = kTailContactFactor * p.d_safe;
  const Trajectory out = replan_free_tails(p, shifted);
  int replanned_agents = 0;
  for (int i = 0; i < p.num_agents(); ++i) {
    // The agent's last sample within `contact` of another one, in the shifted plan.
    int last = 0;
    for (int j = 0; j < p.num_agents(); ++j)
      for (int t = 1; t <= p.horizon; ++t)
        if (j != i && (p.agents[i].C * (shifted.states[i].col(t)) - p.agents[j].C * shifted.states[j].col(t)).norm() < contact)
          last = std::max(last, t);
    EXPECT_LT(max_difference(out.states[i].leftCols(last + 1), shifted.states[i].leftCols(last + 1)), 1e-15) << i;
    EXPECT_LT(max_difference(out.inputs[i].leftCols(last), shifted.inputs[i].leftCols(last)), 1e-15) << i;
    if (last < p.horizon && max_difference(out.states[i], shifted.states[i]) > 1e-3) ++replanned_agents;
    // The re-planned tail follows the dynamics and the input box.
    EXPECT_TRUE((out.inputs[i].array() <= p.agents[i].u_max.replicate(1, p.horizon).array() + 1e-15).all());
    EXPECT_TRUE((out.inputs[i].array() >= p.agents[i].u_min.replicate(1, p.horizon).array() - 1e-15).all());
  }
  EXPECT_GT(replanned_agents, 0);  // the shift's held last input is not the tracking optimum
  EXPECT_LT(dynamics_residual(p, out), 1e-12);
  EXPECT_GE(min_separation(p, out).distance, p.d_safe - 1e-9);
  // A re-planned tail stays free: no new contact where the shifted plan had none.
  for (const AgentPair& pair : p.pairs)
    for (int t = 1; t <= p.horizon; ++t) {
      const double now = (p.agents[pair.i].C * out.states[pair.i].col(t) - p.agents[pair.j].C * out.states[pair.j].col(t)).norm();
      const double before = (p.agents[pair.i].C * shifted.states[pair.i].col(t) - p.agents[pair.j].C * shifted.states[pair.j].col(t)).norm();
      if (before >= contact) EXPECT_GE(now, contact) << pair.i << "-" << pair.j << " at " << t;
    }
  // The re-planned tails are closer to the next solve's solution than the shift's.
  solver.update(ProblemParameters{[&] { std::vector<Vector> x; for (const AgentModel& a : p.agents) x.push_back(a.x0); return x; }(),
                                  [&] { std::vector<Matrix> x; for (const AgentModel& a : p.agents) x.push_back(a.reference); return x; }()});
  const SqpResult next = solver.solve(out, DualStart::ShiftedPrevious);
  ASSERT_EQ(next.status, Status::Solved) << next.message;
  double from_replanned = 0.0, from_shifted = 0.0;
  for (int i = 0; i < p.num_agents(); ++i) {
    from_replanned = std::max(from_replanned, max_difference(out.states[i], next.trajectory.states[i]));
    from_shifted = std::max(from_shifted, max_difference(shifted.states[i], next.trajectory.states[i]));
  }
  EXPECT_LT(from_replanned, 0.5 * from_shifted);
}

TEST(WarmStart, ReplansThatComeIntoContactAreUndone) {
  // Crossing-2 at rest: no contact anywhere (the agents are 18 m apart), and each agent's own
  // LQR plan runs straight through the other's: both keep the guess.
  const Problem p = make_crossing(2, 0);
  const Trajectory rest = rest_trajectory(p);
  const Trajectory out = replan_free_tails(p, rest);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(out.states[i], rest.states[i]);
    EXPECT_EQ(out.inputs[i], rest.inputs[i]);
  }
  // With a third agent far from both (on the x axis, 40 m out), that one is re-planned alone.
  Problem q = make_crossing(3, 0);
  q.agents[2].x0 << 40.0, 0.0, 0.0, 0.0;
  for (int t = 0; t <= q.horizon; ++t) q.agents[2].reference.col(t) << 40.0, 0.5 * t, 0.0, 0.5;
  q.agents[2].x_min[0] = -50.0;
  q.agents[2].x_max[0] = 50.0;
  q.agents[2].x_max[1] = 50.0;
  const Trajectory r3 = rest_trajectory(q);
  const Trajectory o3 = replan_free_tails(q, r3);
  EXPECT_GT(max_difference(o3.states[2], r3.states[2]), 1.0);
  EXPECT_GE(min_separation(q, o3).distance, q.d_safe);
}

TEST(WarmStart, BadInputIsNamed) {
  const Problem p = make_crossing(3, 0);
  Trajectory t = rest_trajectory(p);
  test::expect_invalid([&] { replan_free_tails(p, t, -1.0); }, "contact_distance", "finite distance");
  t.inputs[1] = Matrix::Zero(2, 3);
  test::expect_invalid([&] { replan_free_tails(p, t); }, "guess", "agent 1");
  const TailReplanner replanner(p);
  const Problem other = make_crossing(4, 0);
  test::expect_invalid([&] { replanner.replan(other, rest_trajectory(other)); }, "problem", "3 agents, horizon 20");
}

TEST(WarmStart, AReplannerServesEveryStepOfItsStructure) {
  // The gains depend on the structure only: one replanner, new parameters, the same answer as a
  // fresh one (bit for bit).
  const Problem p0 = make_crossing(5, 4);
  const TailReplanner replanner(p0);
  Problem p = p0;
  for (AgentModel& a : p.agents) {  // the next step's parameters: references one on, starts moved
    a.reference.leftCols(p.horizon) = Matrix(a.reference.rightCols(p.horizon));
    a.x0[0] += 0.1;
  }
  const Trajectory rest = rest_trajectory(p);
  const Trajectory kept = replanner.replan(p, rest), fresh = replan_free_tails(p, rest);
  for (int i = 0; i < p.num_agents(); ++i) {
    EXPECT_EQ(kept.states[i], fresh.states[i]);
    EXPECT_EQ(kept.inputs[i], fresh.inputs[i]);
  }
}

TEST(WarmStart, ClosedLoopNeedsFarFewerIterations) {
  // crossing-10 closed loop, the same plant either way: the re-planned tails at least halve the
  // warm steps' ADMM iterations (counts, not times), every step solved, no collision.
  const Problem p = make_crossing(10, 2);
  long iterations[2] = {0, 0};
  for (const bool replan : {false, true}) {
    MpcSettings mpc;
    mpc.steps = 25;
    mpc.replan_tails = replan;
    const MpcResult r = MpcSimulation("turbo", SqpSettings{}, mpc).run(p);
    EXPECT_EQ(r.summary.solved_steps, mpc.steps) << replan;
    EXPECT_EQ(r.summary.collisions, 0);
    EXPECT_EQ(r.summary.goals_reached, p.num_agents());
    for (const MpcStepRecord& k : r.steps)
      if (k.step > 0) iterations[replan] += k.admm_iterations;
  }
  EXPECT_LT(2 * iterations[1], iterations[0]) << iterations[0] << " vs " << iterations[1];
}

}  // namespace
}  // namespace turboadmm
