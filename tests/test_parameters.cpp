// A control step's parameters (x0, references; problem/parameters.hpp): checked before they
// change anything, the receding-horizon shift, and update() on the solvers — the same solution
// as a fresh setup with the new parameters, and with the shifted duals far fewer iterations.
#include <chrono>
#include <limits>
#include <thread>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

double max_difference(const Trajectory& a, const Trajectory& b) {
  double d = 0.0;
  for (size_t i = 0; i < a.states.size(); ++i) {
    d = std::max(d, (a.states[i] - b.states[i]).lpNorm<Eigen::Infinity>());
    d = std::max(d, (a.inputs[i] - b.inputs[i]).lpNorm<Eigen::Infinity>());
  }
  return d;
}

// The next control step of a solved problem: x0 = the solution's x_1, references one step
// on (the last held), and the shifted solution as the guess.
struct Step {
  ProblemParameters parameters;
  Trajectory guess;
};

Step next_step(const Problem& p, const Trajectory& solution, bool shift_references) {
  Step s;
  s.guess = shift_trajectory(p, solution);
  for (const Matrix& x : s.guess.states) s.parameters.x0.push_back(x.col(0));
  if (shift_references)
    for (const AgentModel& a : p.agents) {
      Matrix r = a.reference;
      r.leftCols(p.horizon) = a.reference.rightCols(p.horizon);
      s.parameters.reference.push_back(r);
    }
  return s;
}

TEST(Parameters, BadParametersAreRejectedAndChangeNothing) {
  Problem p = make_crossing(4, 0);
  const Problem before = p;
  ProblemParameters q = parameters_of(p);
  q.x0.pop_back();
  test::expect_invalid([&] { apply_parameters(p, q); }, "parameters.x0", "3 entries for 4 agents");
  q = parameters_of(p);
  q.x0[2] = Vector::Zero(2);
  test::expect_invalid([&] { apply_parameters(p, q); }, "parameters.x0[2]", "expected 4 entries");
  q = parameters_of(p);
  q.x0[1][3] = std::numeric_limits<double>::quiet_NaN();
  test::expect_invalid([&] { apply_parameters(p, q); }, "parameters.x0[1]", "must be finite");
  q = parameters_of(p);
  q.reference[3] = Matrix::Zero(4, 1);
  test::expect_invalid([&] { apply_parameters(p, q); }, "parameters.reference[3]", "got 1 of 4");
  q = parameters_of(p);
  q.x0[3] = q.x0[0];  // on top of agent 0
  test::expect_invalid([&] { apply_parameters(p, q); }, "parameters.x0[3]", "infeasible start");
  // A start 5e-7 m inside d_safe — where a solved plan may end (collision_tolerance 1e-6): refused
  // without a tolerance, accepted with it (the solvers' update() passes theirs).
  Problem close = p;
  q = parameters_of(p);
  const Vector gap = p.agents[1].C * q.x0[1] - p.agents[0].C * q.x0[0];
  q.x0[1].head(2) = p.agents[0].C * q.x0[0] + gap.normalized() * (p.d_safe - 5e-7);
  test::expect_invalid([&] { apply_parameters(close, q); }, "parameters.x0[1]", "infeasible start");
  apply_parameters(close, q, 1e-6);
  EXPECT_EQ(close.agents[1].x0, q.x0[1]);
  for (int i = 0; i < p.num_agents(); ++i) {  // nothing written by any of them
    EXPECT_EQ(p.agents[i].x0, before.agents[i].x0);
    EXPECT_EQ(p.agents[i].reference, before.agents[i].reference);
  }
  // Good ones are written; an empty field keeps every agent's.
  ProblemParameters good;
  good.x0 = parameters_of(p).x0;
  good.x0[0][2] = 0.25;
  apply_parameters(p, good);
  EXPECT_EQ(p.agents[0].x0[2], 0.25);
  EXPECT_EQ(p.agents[1].reference, before.agents[1].reference);
}

TEST(Parameters, ShiftOfADynamicallyConsistentTrajectoryIsExact) {
  const Problem p = make_crossing(3, 1);
  std::vector<Matrix> inputs;
  for (int i = 0; i < p.num_agents(); ++i) {
    Matrix u(2, p.horizon);
    for (int t = 0; t < p.horizon; ++t) u.col(t) << 0.1 * std::sin(t + i), 0.1 * std::cos(2 * t - i);
    inputs.push_back(u);
  }
  const Trajectory x = rollout(p, inputs);
  const Trajectory s = shift_trajectory(p, x);
  Problem next = p;
  ProblemParameters q;
  for (const Matrix& states : x.states) q.x0.push_back(states.col(1));
  apply_parameters(next, q);
  for (int i = 0; i < p.num_agents(); ++i) {
    EXPECT_EQ(s.states[i].leftCols(p.horizon), x.states[i].rightCols(p.horizon));  // bitwise
    EXPECT_EQ(s.inputs[i].leftCols(p.horizon - 1), x.inputs[i].rightCols(p.horizon - 1));
    EXPECT_EQ(s.inputs[i].col(p.horizon - 1), x.inputs[i].col(p.horizon - 1));  // held
  }
  EXPECT_LE(dynamics_residual(next, s), 1e-14);  // the new last state follows the dynamics too
  Trajectory bad = x;
  bad.inputs[1] = Matrix::Zero(2, p.horizon - 1);
  test::expect_invalid([&] { shift_trajectory(p, bad); }, "trajectory[1]", "inputs of 2");
}

// An agent QP that follows new parameters is the QP built for them: by qpOASES (its
// hotstart along the new bounds) and by the working-set maps, in both forms.
TEST(Parameters, AgentQpWithNewParametersIsTheFreshOne) {
  const Problem p = make_crossing(4, 3);
  AgentModel a = p.agents[1];
  const int T = p.horizon, n = a.state_dim();
  const Matrix CtC = a.C.transpose() * a.C;
  std::vector<Matrix> H(T, a.Q + 15.0 * CtC);
  H.back() = a.Q_T + 15.0 * CtC;
  const Matrix P = 15.0 * a.C.transpose();
  Matrix h0 = Matrix::Constant(n, T, -2.0);
  AgentModel moved = a;
  moved.x0 << a.x0[0] + 0.4, a.x0[1] - 0.3, 0.9 * a.x_max[2], 0.2;  // fast: the velocity box acts
  const Matrix h1 = h0 * 1.3 + Matrix::Constant(n, T, 0.5);
  const Vector s = Vector::Constant(2 * T, 0.05);
  auto gradient = [&](const Matrix& h) {  // z order: 0 on inputs, h_t + P s_t on x_t
    const int m = a.input_dim();
    Vector g = Vector::Zero(T * (n + m));
    for (int t = 0; t < T; ++t) g.segment(t * (n + m) + m, n) = h.col(t) + P * s.segment(2 * t, 2);
    return g;
  };
  for (AgentQpForm form : {AgentQpForm::Sparse, AgentQpForm::Condensed}) {
    SCOPED_TRACE(to_string(form));
    AgentQpOptions o;
    o.form = form;
    AgentQp updated(a, T, H, o), fresh(moved, T, H, o);
    if (form == AgentQpForm::Condensed) {
      updated.set_gradient_model(h0, P);
      fresh.set_gradient_model(h1, P);
    }
    ASSERT_EQ(updated.solve_cold(gradient(h0)).status, Status::Solved);
    const Vector before = updated.primal();
    if (form == AgentQpForm::Condensed) ASSERT_EQ(updated.solve_by_working_set(s).status, Status::Solved);
    updated.update_parameters(moved.x0, h1);
    ASSERT_EQ(fresh.solve_cold(gradient(h1)).status, Status::Solved);
    const double scale = std::max(1.0, fresh.primal().lpNorm<Eigen::Infinity>());
    if (form == AgentQpForm::Condensed) {
      const AgentQpOutcome by_maps = updated.solve_by_working_set(s);
      ASSERT_EQ(by_maps.status, Status::Solved);
      EXPECT_LE((updated.primal() - fresh.primal()).lpNorm<Eigen::Infinity>(), 1e-9 * scale);
    }
    ASSERT_EQ(updated.solve_hot(gradient(h1)).status, Status::Solved);
    EXPECT_LE((updated.primal() - fresh.primal()).lpNorm<Eigen::Infinity>(), 1e-9 * scale);
    EXPECT_GT((updated.primal() - before).lpNorm<Eigen::Infinity>(), 1e-2);  // the change mattered
  }
}

SqpSettings sqp_loop() {
  SqpSettings s;
  s.outer = OuterLoop::Sqp;
  return s;
}

// update() + solve(guess) solves what setup() with the new parameters + solve(guess) does, to
// rounding, for the ADMM loop, turbo in the SQP loop, and a centralized backend (its update
// is a setup).
TEST(Parameters, UpdateThenSolveEqualsAFreshSetup) {
  struct Case {
    const char* spec;
    SqpSettings settings;
  };
  const Case cases[] = {{"turbo", SqpSettings{}}, {"turbo", sqp_loop()}, {"osqp", SqpSettings{}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.spec) + (c.settings.outer == OuterLoop::Sqp ? " (SQP loop)" : ""));
    const Problem p = make_crossing(6, 2);
    Solver solver(c.spec, c.settings);
    solver.setup(p);
    SqpResult last = solver.solve();
    ASSERT_EQ(last.status, Status::Solved) << last.message;
    for (int k = 0; k < 2; ++k) {
      const Step step = next_step(solver.problem(), last.trajectory, k == 1);
      solver.update(step.parameters);
      const SqpResult updated = solver.solve(step.guess);
      Problem next = solver.problem();
      Solver fresh(c.spec, c.settings);
      fresh.setup(next);
      const SqpResult reference = fresh.solve(step.guess);
      ASSERT_EQ(updated.status, Status::Solved) << updated.message;
      ASSERT_EQ(reference.status, Status::Solved) << reference.message;
      // Rounding: the updated solver reaches the first activation's Hessians by rank updates of
      // its last ones (updatable_cholesky), the fresh one from all copies (measured 2e-8).
      EXPECT_LE(max_difference(updated.trajectory, reference.trajectory), 1e-7);
      EXPECT_EQ(updated.iterations, reference.iterations);
      for (int i = 0; i < p.num_agents(); ++i) EXPECT_EQ(updated.trajectory.states[i].col(0), step.parameters.x0[i]);
      last = updated;
    }
  }
}

// The receding-horizon step: references and solution shifted, duals shifted too — the solve
// starts next to its answer and takes far fewer ADMM iterations than from zero duals, to the
// same (collision-free) solution within the tolerances.
TEST(Parameters, ShiftedDualsStartTheNextStepNearItsAnswer) {
  for (int N : {6, 14}) {
    SCOPED_TRACE(N);
    Solver warm("turbo"), cold("turbo");
    warm.setup(make_crossing(N, 0));
    cold.setup(make_crossing(N, 0));
    SqpResult w = warm.solve(), c = cold.solve();
    ASSERT_EQ(w.status, Status::Solved);
    for (int k = 0; k < 2; ++k) {
      const Step step = next_step(warm.problem(), w.trajectory, true);
      warm.update(step.parameters);
      cold.update(step.parameters);
      w = warm.solve(step.guess, DualStart::ShiftedPrevious);
      c = cold.solve(step.guess, DualStart::Zero);
      ASSERT_EQ(w.status, Status::Solved) << w.message;
      ASSERT_EQ(c.status, Status::Solved) << c.message;
      EXPECT_LT(2 * warm.admm_loop_info()->iterations, cold.admm_loop_info()->iterations);
      EXPECT_NEAR(w.objective, c.objective, 1e-3 * c.objective);
      EXPECT_GE(w.min_separation.distance, warm.problem().d_safe - warm.settings().collision_tolerance);
    }
  }
}

TEST(Parameters, UpdateNeedsASetupAndKeepsTheSolverOnBadInput) {
  Solver solver("turbo");
  test::expect_invalid([&] { solver.update(ProblemParameters{}); }, "update", "before a successful setup");
  const Problem p = make_crossing(4, 1);
  solver.setup(p);
  ProblemParameters bad = parameters_of(p);
  bad.x0[2] = bad.x0[1];
  test::expect_invalid([&] { solver.update(bad); }, "parameters.x0[2]", "infeasible start");
  const SqpResult r = solver.solve();  // still the problem it was set up with
  ASSERT_EQ(r.status, Status::Solved);
  EXPECT_EQ(r.trajectory.states[2].col(0), p.agents[2].x0);
  Solver sqp("osqp");
  sqp.setup(p);
  const SqpResult refused = sqp.solve(reference_trajectory(p), DualStart::ShiftedPrevious);
  EXPECT_EQ(refused.status, Status::InvalidInput);
}

}  // namespace
}  // namespace turboadmm

namespace turboadmm {
namespace {

// The whole-solve time limit (SqpSettings::time_limit_s): a TimeLimit status whose trajectory,
// when the message says it is the best checked iterate, passes the problem's checks
// (recomputed here), and otherwise is labelled as failing them. The iteration probe sleeps so
// that the limit falls after a few ADMM periods whatever the machine's speed.
void expect_honest_time_limit(const Problem& p, const SqpResult& r, const SqpSettings& s) {
  test::expect_honest_early_stop(p, r, s, Status::TimeLimit, "time limit (");
}

// The probe sleeps past the limit after iteration `at`: the solve stops at iteration at + 1,
// whatever the machine's (or a sanitizer's) speed.
void sleep_after(NonconvexAdmmSolver& solver, int at, double seconds) {
  solver.set_iteration_probe([at, seconds](int k) {
    if (k == at) std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  });
}

TEST(TimeLimit, TheAdmmLoopReturnsItsBestCheckedIterateOrSaysThereIsNone) {
  SqpSettings s;
  s.time_limit_s = 1.0;
  const Problem p = make_crossing(6, 0);
  NonconvexAdmmSolver solver(AdmmSettings{}, s);
  solver.setup(p);
  // Stopped at the first iteration: the agents still follow their references through the
  // centre (copies at the reference), so no iterate passes.
  SqpSettings at_once = s;
  at_once.time_limit_s = 1e-9;
  NonconvexAdmmSolver first(AdmmSettings{}, at_once);
  first.setup(p);
  const SqpResult early = first.solve();
  expect_honest_time_limit(p, early, at_once);
  EXPECT_EQ(first.last_info().iterations, 1);
  EXPECT_NE(early.message.find("no iterate passed"), std::string::npos) << early.message;
  // Stopped at iteration 225 of ~256: the period ends before include collision-free ones (the
  // 22nd); the lowest objective among them is returned, labelled.
  sleep_after(solver, 224, 1.2);
  const SqpResult late = solver.solve();
  expect_honest_time_limit(p, late, s);
  EXPECT_EQ(solver.last_info().iterations, 225);
  EXPECT_NE(late.message.find("the best iterate that passes"), std::string::npos) << late.message;
  EXPECT_NEAR(late.objective, objective(p, late.trajectory), 1e-9 * late.objective);
}

TEST(TimeLimit, TheSqpLoopStopsBetweenQps) {
  SqpSettings s;
  s.outer = OuterLoop::Sqp;
  s.time_limit_s = 1e-9;  // over after the first QP
  const Problem p = make_crossing(4, 2);
  Solver solver("osqp", s);
  solver.setup(p);
  const SqpResult r = solver.solve();
  expect_honest_time_limit(p, r, s);
  EXPECT_EQ(r.iterations, 1);
  SqpSettings bad;
  bad.time_limit_s = 0.0;
  test::expect_invalid([&] { bad.validate(); }, "sqp.time_limit_s", "must be > 0");
}

}  // namespace
}  // namespace turboadmm
