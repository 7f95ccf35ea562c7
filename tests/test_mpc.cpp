// Closed-loop MPC on the problem's plant (mpc/mpc_simulation.hpp): facts recomputed from the
// plant's states, never the solver's word.
#include "test_helpers.hpp"

namespace turboadmm {
namespace {

MpcSettings steps(int k) {
  MpcSettings m;
  m.steps = k;
  return m;
}

TEST(MpcSimulation, CrossingSixReachesEveryGoalWithoutCollision) {
  const Problem p = make_crossing(6, 1);
  const MpcResult r = MpcSimulation("turbo", SqpSettings{}, steps(28)).run(p);
  ASSERT_EQ(r.steps.size(), 28u);
  EXPECT_EQ(r.summary.solved_steps, 28);
  EXPECT_EQ(r.summary.fallbacks, 0);
  EXPECT_EQ(r.summary.collisions, 0);
  EXPECT_EQ(r.summary.goals_reached, 6);
  // The plant: x_k+1 = A x_k + B u_k exactly (no disturbance), from x0; separation recomputed.
  double min_sep = 1e300;
  for (int i = 0; i < p.num_agents(); ++i) {
    const AgentModel& a = p.agents[i];
    const Matrix& x = r.executed.states[i];
    ASSERT_EQ(x.cols(), 29);
    EXPECT_EQ(x.col(0), a.x0);
    for (int k = 0; k < 28; ++k) {
      EXPECT_LE((x.col(k + 1) - a.A * x.col(k) - a.B * r.executed.inputs[i].col(k)).lpNorm<Eigen::Infinity>(), 1e-12);
      EXPECT_LE(((r.executed.inputs[i].col(k) - a.u_max).array()).maxCoeff(), 1e-7);  // the plan's boxes held
      EXPECT_LE(((a.u_min - r.executed.inputs[i].col(k)).array()).maxCoeff(), 1e-7);
    }
    EXPECT_LE((a.C * x.col(28) - a.C * a.reference.col(p.horizon)).norm(), 0.1);
  }
  for (int k = 0; k <= 28; ++k)
    for (const AgentPair& e : p.pairs)
      min_sep = std::min(min_sep, (p.agents[e.i].C * r.executed.states[e.i].col(k) -
                                   p.agents[e.j].C * r.executed.states[e.j].col(k)).norm());
  EXPECT_GE(min_sep, p.d_safe - SqpSettings{}.collision_tolerance);
  EXPECT_DOUBLE_EQ(min_sep, r.summary.min_separation);
  // Between the samples: recorded per step, the summary their minimum, along the exact motion.
  EXPECT_TRUE(r.summary.between_exact);
  double between = 1e300;
  int close = 0;
  for (const MpcStepRecord& s : r.steps) {
    between = std::min(between, s.between_min_separation);
    close += s.between_min_separation < p.d_safe - SqpSettings{}.collision_tolerance;
  }
  EXPECT_DOUBLE_EQ(between, r.summary.min_separation_between);
  EXPECT_EQ(close, r.summary.collisions_between);
  // Warm-started steps: each far cheaper than the cold first one.
  for (size_t k = 1; k < r.steps.size(); ++k) EXPECT_LT(3 * r.steps[k].admm_iterations, r.steps[0].admm_iterations) << k;
}

TEST(MpcSimulation, EveryStepIsLabelledAndTheSummaryAddsUp) {
  MpcSettings m = steps(12);
  m.disturbance = 0.05;  // the plans touch d_safe: noise pushes agents within it, later steps fail
  m.seed = 3;
  const MpcResult r = MpcSimulation("turbo", SqpSettings{}, m).run(make_crossing(6, 0));
  int solved = 0, fallbacks = 0;
  for (const MpcStepRecord& s : r.steps) {
    EXPECT_NE(s.status, Status::Unsolved);
    EXPECT_EQ(s.fallback, s.status != Status::Solved);
    if (s.fallback) EXPECT_FALSE(s.message.empty());
    solved += s.status == Status::Solved;
    fallbacks += s.fallback;
  }
  EXPECT_EQ(r.summary.solved_steps, solved);
  EXPECT_EQ(r.summary.fallbacks, fallbacks);
  EXPECT_GE(r.summary.p99_step_time_s, r.summary.median_step_time_s);
  EXPECT_GE(r.summary.max_step_time_s, r.summary.p99_step_time_s);
}

// Two agents 3 m apart at both samples that pass through each other in between (the issue's
// |v| = 3 m/s, dt = 1 s): the samples see nothing, the between-sample check sees it.
TEST(BetweenSamples, CatchesAPassThroughTheSamplesMiss) {
  Problem p;
  p.horizon = 1;
  p.d_safe = 2.0;
  for (double side : {-1.0, 1.0}) {
    AgentModel a = test::double_integrator_2d(1.0);
    a.Q = Matrix::Identity(4, 4);
    a.R = Matrix::Identity(2, 2);
    a.Q_T = a.Q;
    a.x_min = Vector::Constant(4, -1e9);
    a.x_max = Vector::Constant(4, 1e9);
    a.u_min = Vector::Constant(2, -1e9);
    a.u_max = Vector::Constant(2, 1e9);
    a.x0 = Vector(4);
    a.x0 << 1.5 * side, 0.0, -3.0 * side, 0.0;
    a.reference = Matrix::Zero(4, 2);
    p.agents.push_back(a);
  }
  p.pairs = all_pairs(2);
  const Trajectory x = rollout(p, {Matrix::Zero(2, 1), Matrix::Zero(2, 1)});
  EXPECT_NEAR(min_separation(p, x).distance, 3.0, 1e-12);  // both samples 3 m apart
  EXPECT_GT(double_integrator_dt(p.agents[0]), 0.0);
  const BetweenSamples b = min_separation_between_samples(p, x, 10);
  EXPECT_TRUE(b.exact);
  EXPECT_LT(b.closest.distance, 0.3);  // |3 − 6 s| at s = 5/11: 3/11
  EXPECT_EQ(b.closest.step, 0);
  EXPECT_EQ(b.closest.agent_i, 0);
  EXPECT_EQ(b.closest.agent_j, 1);
  Problem other = p;
  other.agents[0].B *= 1.5;  // no longer a double integrator: the chord, labelled an estimate
  EXPECT_EQ(double_integrator_dt(other.agents[0]), 0.0);
  EXPECT_FALSE(min_separation_between_samples(other, rollout(other, {Matrix::Zero(2, 1), Matrix::Zero(2, 1)})).exact);
  test::expect_invalid([&] { min_separation_between_samples(p, x, 0); }, "subsamples", ">= 1");
}

// A per-step time limit that no warm step can meet (the real-time mode at its harshest): the
// cold first solve, unlimited, plans; every later step is labelled time_limit and either follows
// a plan that passed the checks or keeps to the last plan — which, with no disturbance, keeps the
// plant collision-free at the samples for the horizon.
TEST(MpcSimulation, TimeLimitedStepsAreLabelledAndKeepToACheckedPlan) {
  SqpSettings s;
  s.time_limit_s = 1e-9;
  const Problem p = make_crossing(6, 2);
  const MpcResult r = MpcSimulation("turbo", s, steps(12)).run(p);
  ASSERT_EQ(r.steps.size(), 12u);
  EXPECT_EQ(r.steps[0].status, Status::Solved);
  // Every later step stops at its first iteration's limit check — unless that iteration already
  // converged (the convergence test comes first: the re-planned warm start is often exact).
  int limited = 0;
  for (size_t k = 1; k < r.steps.size(); ++k) {
    if (r.steps[k].status == Status::Solved) {
      EXPECT_EQ(r.steps[k].admm_iterations, 1) << k;
      continue;
    }
    ++limited;
    EXPECT_EQ(r.steps[k].status, Status::TimeLimit) << k;
    EXPECT_NE(r.steps[k].message.find("time limit"), std::string::npos) << r.steps[k].message;
  }
  EXPECT_GE(limited, 3);
  EXPECT_EQ(r.summary.collisions, 0);
  EXPECT_GE(r.summary.min_separation, p.d_safe - s.collision_tolerance);
  MpcSettings bad;
  bad.first_solve_time_limit_s = 0.0;
  test::expect_invalid([&] { MpcSimulation("turbo", s, bad); }, "mpc.first_solve_time_limit_s", "> 0");
}

TEST(MpcSimulation, BadSettingsAreRejected) {
  MpcSettings m;
  m.steps = 0;
  test::expect_invalid([&] { MpcSimulation("turbo", SqpSettings{}, m); }, "mpc.steps", "must be in");
  m = MpcSettings{};
  m.disturbance = -1.0;
  test::expect_invalid([&] { MpcSimulation("turbo", SqpSettings{}, m); }, "mpc.disturbance", ">= 0");
  Problem bad = make_crossing(3, 0);
  bad.agents[1].x0 = bad.agents[0].x0;
  test::expect_invalid([&] { MpcSimulation("turbo", SqpSettings{}, MpcSettings{}).run(bad); }, "agents[1].x0",
                       "infeasible start");
}

// OSQP's solved plans may end within collision_tolerance below d_safe; the plant, following one
// exactly, must be a start the next update() accepts (it once refused them: fallbacks at every
// pass, no disturbance).
TEST(MpcSimulation, ACentralizedSolversPlansLeadToAcceptedStarts) {
  const MpcResult r = MpcSimulation("osqp", SqpSettings{}, steps(16)).run(make_crossing(6, 0));
  for (const MpcStepRecord& s : r.steps) EXPECT_NE(s.status, Status::InvalidInput) << s.step << ": " << s.message;
  EXPECT_EQ(r.summary.collisions, 0);
}

// A goal event: from step 6 on, agent 0 goes to the circle's centre (given as d_p entries,
// free once the others have crossed); the run ends there, and goals_reached counts it against
// the new goal, not its old reference.
TEST(MpcSimulation, AGoalEventSendsAnAgentToANewGoal) {
  const Problem p = make_crossing(6, 1);
  MpcSettings m = steps(36);
  MpcGoalEvent event;
  event.step = 6;
  event.agent = 0;
  event.goal = Vector::Zero(2);
  m.goal_events = {event};
  const MpcResult r = MpcSimulation("turbo", SqpSettings{}, m).run(p);
  const Vector end = p.agents[0].C * r.executed.states[0].col(36);
  EXPECT_LE((end - event.goal).norm(), m.goal_tolerance);
  EXPECT_GT((end - p.agents[0].C * p.agents[0].reference.col(p.horizon)).norm(), 5.0);
  EXPECT_EQ(r.summary.goals_reached, 6);
  EXPECT_EQ(r.summary.collisions, 0);
  EXPECT_EQ(r.summary.fallbacks, 0);
  // Checked against the problem before anything runs.
  m.goal_events[0].goal = Vector::Zero(3);
  test::expect_invalid([&] { MpcSimulation("turbo", SqpSettings{}, m).run(p); }, "mpc.goal_events[0].goal",
                       "4 state or 2 position entries expected, got 3");
  m.goal_events[0].goal = Vector::Zero(2);
  m.goal_events[0].agent = 6;
  test::expect_invalid([&] { MpcSimulation("turbo", SqpSettings{}, m).run(p); }, "mpc.goal_events[0].agent",
                       "must be in [0, 6)");
  m.goal_events[0].agent = 0;
  m.goal_events[0].step = 36;
  test::expect_invalid([&] { MpcSimulation("turbo", SqpSettings{}, m); }, "mpc.goal_events[0].step", "[0, steps)");
}

// Model mismatch: each agent's plant has B·(1 + δ_i), |δ_i| ≤ mismatch, δ_i ≠ 0 — recovered from
// the executed states by least squares — while the planner keeps B. With a safety margin the
// plant stays collision-free at d_safe.
TEST(MpcSimulation, TheMismatchedPlantFollowsItsOwnGains) {
  const Problem p = make_crossing(6, 0);
  MpcSettings m = steps(20);
  m.model_mismatch = 0.1;
  m.seed = 4;
  m.safety_margin = 0.2;
  const MpcSimulation sim("turbo", SqpSettings{}, m);
  EXPECT_NE(sim.spec().find("collision_margin=0.2"), std::string::npos) << sim.spec();
  const MpcResult r = sim.run(p);
  for (int i = 0; i < p.num_agents(); ++i) {
    const AgentModel& a = p.agents[i];
    double num = 0.0, den = 0.0, worst = 0.0;
    for (int k = 0; k < 20; ++k) {
      const Vector Bu = a.B * r.executed.inputs[i].col(k);
      const Vector rest = r.executed.states[i].col(k + 1) - a.A * r.executed.states[i].col(k);
      num += Bu.dot(rest);
      den += Bu.squaredNorm();
    }
    const double gain = num / den;
    for (int k = 0; k < 20; ++k)
      worst = std::max(worst, (r.executed.states[i].col(k + 1) - a.A * r.executed.states[i].col(k) -
                               gain * a.B * r.executed.inputs[i].col(k)).norm());
    EXPECT_LE(worst, 1e-9) << i;  // one gain per agent explains every step
    EXPECT_LE(std::abs(gain - 1.0), 0.1) << i;
    EXPECT_GT(std::abs(gain - 1.0), 1e-6) << i;
  }
  EXPECT_EQ(r.summary.collisions, 0);
  EXPECT_EQ(r.summary.fallbacks, 0);
  // Plans keep d_safe + margin — but for their first sample, the plant's state, which the gains
  // and the margin's use may have put closer.
  double plant = r.summary.min_separation;
  for (const MpcStepRecord& s : r.steps) {
    if (s.status == Status::Solved) EXPECT_GE(s.plan_min_separation, std::min(p.d_safe + 0.2 - 1e-3, plant)) << s.step;
    plant = s.min_separation;
  }
  // The margin needs a solver with collision_margin, given once.
  test::expect_invalid([&] { MpcSimulation("hpipm", SqpSettings{}, m); }, "mpc.safety_margin", "collision_margin");
  test::expect_invalid([&] { MpcSimulation("turbo:collision_margin=0.1", SqpSettings{}, m); }, "mpc.safety_margin",
                       "give one");
}

// The real-time iteration: every step after the first stops at the ADMM budget (or converges
// within it); a stopped step's plan is followed only when it passes the problem's checks
// (recomputed here), and the summary counts those steps.
TEST(MpcSimulation, TheAdmmBudgetBoundsEveryWarmStep) {
  const Problem p = make_crossing(6, 2);
  MpcSettings m = steps(16);
  m.admm_iteration_budget = 6;
  const MpcResult r = MpcSimulation("turbo", SqpSettings{}, m).run(p);
  EXPECT_GT(r.steps[0].admm_iterations, 6);
  int stopped_followed = 0;
  for (size_t k = 1; k < r.steps.size(); ++k) {
    const MpcStepRecord& s = r.steps[k];
    EXPECT_LE(s.admm_iterations, 6) << k;
    EXPECT_TRUE(s.status == Status::Solved || s.status == Status::MaxIterations) << k << " " << to_string(s.status);
    if (s.status == Status::MaxIterations && !s.fallback) {
      ++stopped_followed;
      EXPECT_GE(s.plan_min_separation, p.d_safe - SqpSettings{}.collision_tolerance) << k;
    }
  }
  EXPECT_GT(stopped_followed, 0);
  EXPECT_EQ(r.summary.time_limited_steps, stopped_followed);
  EXPECT_EQ(r.summary.collisions, 0);
  SqpSettings sqp;
  sqp.outer = OuterLoop::Sqp;
  test::expect_invalid([&] { MpcSimulation("turbo", sqp, m).run(p); }, "mpc.admm_iteration_budget", "ADMM outer loop");
}

// The step observer sees each step as it ends and can end the run; the first solve's time
// stands apart from the warm steps' statistics.
TEST(MpcSimulation, TheStepObserverCanEndTheRun) {
  std::vector<int> seen;
  const MpcResult r = MpcSimulation("turbo", SqpSettings{}, steps(20)).run(make_crossing(4, 0), [&](const MpcStepRecord& s) {
    seen.push_back(s.step);
    return s.step == 3 ? ObserverAction::Stop : ObserverAction::Continue;
  });
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3}));
  ASSERT_EQ(r.steps.size(), 4u);
  EXPECT_TRUE(r.summary.interrupted);
  EXPECT_EQ(r.summary.steps, 4);
  EXPECT_EQ(r.executed.states[0].cols(), 5);
  EXPECT_EQ(r.executed.inputs[0].cols(), 4);
  EXPECT_DOUBLE_EQ(r.summary.first_step_time_s, r.steps[0].step_time_s);
  double warm_max = 0.0;
  for (size_t k = 1; k < r.steps.size(); ++k) warm_max = std::max(warm_max, r.steps[k].step_time_s);
  EXPECT_DOUBLE_EQ(r.summary.max_step_time_s, warm_max);
}

}  // namespace
}  // namespace turboadmm
