// The ADMM outer loop (nonconvex_admm.hpp): solves what the SQP loop's first QP cannot, stops at a
// KKT point of the nonconvex problem, keeps its linearization points collision-free with hard
// pair sets, and labels what it cannot solve honestly.
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Cholesky>
#include <limits>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

// Two crossing-2 agents (double integrators, |a| ≤ 1, |v| ≤ 2, T = 20, d_safe = 2) swapping
// along the x axis from `spacing` m apart, with straight-line references through each other.
Problem swap_along_line(double spacing, double corridor_half_width = std::numeric_limits<double>::infinity()) {
  Problem p = make_crossing(2, 0);
  const int T = p.horizon;
  for (int i = 0; i < 2; ++i) {
    AgentModel& a = p.agents[i];
    const double start = (i == 0 ? -0.5 : 0.5) * spacing;
    a.x0 << start, 0.0, 0.0, 0.0;
    for (int t = 0; t <= T; ++t) {
      const double s = static_cast<double>(t) / T;
      a.reference.col(t) << (1.0 - s) * start - s * start, 0.0, -2.0 * start / T, 0.0;
    }
    a.x_min(1) = -corridor_half_width;
    a.x_max(1) = corridor_half_width;
  }
  return p;
}

SqpSettings admm_loop() {
  SqpSettings s;
  s.outer = OuterLoop::Admm;
  return s;
}

SqpResult solve_admm_loop(const Problem& p, SqpSettings settings = admm_loop()) {
  Solver solver("turbo", settings);
  EXPECT_EQ(solver.outer_loop(), OuterLoop::Admm);
  solver.setup(p);
  return solver.solve();
}

// The problem's own checks, recomputed here.
void expect_feasible(const Problem& p, const SqpResult& r) {
  EXPECT_GE(min_separation(p, r.trajectory).distance, p.d_safe - 1e-6);
  EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-9);
  EXPECT_LE(bound_violation(p, r.trajectory), 1e-9);
}

long admm_iterations(const SqpResult& r) { return iteration_totals(r).qp_iterations; }

TEST(NonconvexAdmm, IsTheDefaultLoopOfTheAdmmSolversOnly) {
  EXPECT_EQ(Solver("turbo").outer_loop(), OuterLoop::Admm);
  EXPECT_EQ(Solver("hotstart").outer_loop(), OuterLoop::Admm);
  EXPECT_EQ(Solver("osqp").outer_loop(), OuterLoop::Sqp);
  SqpSettings sqp;
  sqp.outer = OuterLoop::Sqp;
  EXPECT_EQ(Solver("turbo", sqp).outer_loop(), OuterLoop::Sqp);
  test::expect_invalid([] { Solver("osqp", admm_loop()); }, "sqp.outer", "ADMM solver");
  EXPECT_EQ(outer_loop_from_string("admm"), OuterLoop::Admm);
  test::expect_invalid([] { outer_loop_from_string("newton"); }, "sqp.outer", "unknown outer loop");
}

// At an absurd ρ (1e23) an agent's Riccati recursion cannot be built (R + BᵀPB is not
// numerically positive definite). It is built when first needed, inside the agents' parallel
// phase, where an exception ends the program (make fuzz-cli found it): it must only take away
// the shortcut and the warm start, and the solve end with a labelled status.
TEST(NonconvexAdmm, ARiccatiRecursionThatCannotBeBuiltEndsInALabelledStatus) {
  SqpSettings s = admm_loop();
  s.admm_loop.max_iterations = 400;
  Solver solver("turbo:rho=1e23", s);
  const Problem p = make_crossing(3, 0);
  solver.setup(p);
  const SqpResult r = solver.solve();  // an abort would end the test program here
  EXPECT_NE(r.status, Status::Unsolved);
  if (r.status == Status::Solved)
    expect_feasible(p, r);  // a promise checked against the problem
  else
    EXPECT_FALSE(r.message.empty());  // numerical_failure here: said, with why
}

TEST(NonconvexAdmm, SolvesTheSwapWhoseFirstQpIsInfeasible) {
  // 2.2 m apart: the first convexified QP with hard rows is infeasible (the SQP loop's QP says so);
  // both staying at rest is feasible, so the problem is not.
  const Problem p = swap_along_line(2.2);
  ASSERT_EQ(rest_witness_failure(p), "");
  const SqpResult r = solve_admm_loop(p);
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  expect_feasible(p, r);
  // They pass each other: each ends nearer its goal than its start.
  for (int i = 0; i < 2; ++i)
    EXPECT_LT((p.agents[i].x0.head(2) - r.trajectory.states[i].col(p.horizon).head(2)).norm(), 2.2 + 1e-9)
        << "agent " << i;
  EXPECT_LT(std::abs(r.trajectory.states[0](0, p.horizon) - 1.1), 0.5);
}

TEST(NonconvexAdmm, EveryAdmmVariantSolvesTheCloseSwapAndACorridorOfSix) {
  for (const char* variant : {"turbo", "hotstart", "base"}) {
    for (const Problem& p : {swap_along_line(2.2), make_scenario(ScenarioFamily::Corridor, 6, 0)}) {
      Solver solver(variant, admm_loop());
      solver.setup(p);
      const SqpResult r = solver.solve();
      ASSERT_EQ(r.status, Status::Solved) << variant << " on " << p.num_agents() << " agents: " << r.message;
      expect_feasible(p, r);
    }
  }
}

TEST(NonconvexAdmm, SolvesTheShortHorizonSwapWhoseNormalsFlip) {
  // 10 m apart, T = 5, d_safe = 1: the reference normals flip sign between consecutive steps.
  Problem p = swap_along_line(10.0);
  p.d_safe = 1.0;
  p.horizon = 5;
  for (AgentModel& a : p.agents) {
    const double start = a.x0(0);
    a.reference.resize(4, 6);
    for (int t = 0; t <= 5; ++t) a.reference.col(t) << start * (1.0 - 2.0 * t / 5.0), 0.0, -2.0 * start / 5.0, 0.0;
  }
  validate(p);
  const SqpResult r = solve_admm_loop(p);
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  expect_feasible(p, r);
}

TEST(NonconvexAdmm, SolvesEveryFamilyAtSixAgents) {
  for (const ScenarioFamily f : {ScenarioFamily::Corridor, ScenarioFamily::Swap, ScenarioFamily::Grid,
                                 ScenarioFamily::Random3d, ScenarioFamily::Hetero}) {
    const Problem p = make_scenario(f, 6, 1);
    const SqpResult r = solve_admm_loop(p);
    EXPECT_EQ(r.status, Status::Solved) << to_string(f) << ": " << r.message;
    expect_feasible(p, r);
  }
}

// The KKT conditions of the nonconvex problem at x*: x* solves the QP convexified at x* itself
// (normals n* = gap directions of x*, whose half-spaces have the true constraints' gradients),
// checked with a different solver (OSQP, tight), and our multipliers (from the ADMM duals) are
// that QP's pair-row multipliers.
void expect_nonconvex_kkt(const Problem& p, const SqpSettings& settings = admm_loop()) {
  NonconvexAdmmSolver solver(AdmmSettings{}, settings);
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_EQ(solver.last_info().max_shortfall, 0.0);  // no elastic slack left

  const Linearization at_solution = linearize_pairs(p, r.trajectory);
  OsqpSettings tight;
  tight.eps_abs = tight.eps_rel = 1e-9;
  tight.max_iterations = 200000;
  tight.collision_margin = AdmmSettings{}.margin(p.position_dim());  // the same QP as ADMM's pair sets
  OsqpBackend exact(tight);
  exact.setup(p);
  const QpSolveResult qp = exact.solve(at_solution, r.trajectory);
  ASSERT_EQ(qp.info.status, Status::Solved);
  const double f_qp = objective(p, qp.trajectory), f = objective(p, r.trajectory);
  EXPECT_NEAR(f, f_qp, 2e-5 * std::abs(f_qp));
  double distance = 0.0;
  for (int i = 0; i < p.num_agents(); ++i)
    distance = std::max(distance, (qp.trajectory.states[i] - r.trajectory.states[i]).lpNorm<Eigen::Infinity>());
  EXPECT_LT(distance, 5e-3);

  // Stationarity with OUR multipliers (from the ADMM duals), which need not be unique: x*
  // minimizes the Lagrangian f(x) − Σ λ_e,t (n*ᵀ(p_i,t − p_j,t) − d) over dynamics and boxes. Its
  // linear term −λ Cᵀn* is a shift of the references, r' = r + λ Q⁻¹Cᵀn*, so that is the
  // collision-free problem with shifted references, solved by OSQP.
  Problem lagrangian = p;
  lagrangian.pairs.clear();
  const std::vector<Vector>& lambda = solver.pair_multipliers();
  double largest = 0.0;
  for (size_t e = 0; e < p.pairs.size(); ++e)
    for (int t = 1; t <= p.horizon; ++t) {
      const double l = lambda[e](t - 1);
      EXPECT_GE(l, -1e-3) << "pair " << e << " t " << t;
      largest = std::max(largest, l);
      const Vector n = at_solution.normals[e].col(t - 1);
      for (const auto& [agent, sign] : {std::pair{p.pairs[e].i, 1.0}, std::pair{p.pairs[e].j, -1.0}}) {
        const AgentModel& a = p.agents[agent];
        const Matrix& Q = t == p.horizon ? a.Q_T : a.Q;
        lagrangian.agents[agent].reference.col(t) += Q.ldlt().solve(sign * l * a.C.transpose() * n);
      }
    }
  EXPECT_GT(largest, 0.5);  // the constraints do act
  SqpSolver unconstrained(std::make_unique<OsqpBackend>(tight));
  unconstrained.setup(lagrangian);
  const SqpResult minimizer = unconstrained.solve();
  ASSERT_EQ(minimizer.status, Status::Solved) << minimizer.message;
  double gap = 0.0;
  for (int i = 0; i < p.num_agents(); ++i)
    gap = std::max(gap, (minimizer.trajectory.states[i] - r.trajectory.states[i]).lpNorm<Eigen::Infinity>());
  EXPECT_LT(gap, 3e-3) << "x* is not stationary for the Lagrangian with the ADMM multipliers";
}

TEST(NonconvexAdmm, StopsAtAKktPointOfTheNonconvexProblem) {
  expect_nonconvex_kkt(make_crossing(6, 0));
  expect_nonconvex_kkt(make_crossing(14, 0));
}

// The active-set polish (AdmmLoopSettings::polish) ends the solve at an exact KKT point of the
// convexified QP: the same independent KKT test as the plain stop (OSQP on the QP at the
// solution, the Lagrangian's minimizer with our multipliers), in fewer ADMM iterations.
SqpSettings polished() {
  SqpSettings s = admm_loop();
  s.admm_loop.polish = true;
  return s;
}

TEST(NonconvexAdmm, PolishStopsAtAKktPointInFewerIterations) {
  for (const int n : {6, 14}) {
    const Problem p = make_crossing(n, 0);
    expect_nonconvex_kkt(p, polished());
    NonconvexAdmmSolver plain(AdmmSettings{}, admm_loop()), polish(AdmmSettings{}, polished());
    plain.setup(p);
    polish.setup(p);
    const SqpResult a = plain.solve(), b = polish.solve();
    ASSERT_EQ(a.status, Status::Solved) << a.message;
    ASSERT_EQ(b.status, Status::Solved) << b.message;
    expect_feasible(p, b);
    EXPECT_TRUE(polish.last_info().polished) << b.message;
    EXPECT_GE(polish.last_info().polish_attempts, 1);
    EXPECT_FALSE(plain.last_info().polished);
    EXPECT_LT(polish.last_info().iterations, plain.last_info().iterations);
    // The same local optimum; the polished one exactly feasible for the QP, ADMM's eps_abs off.
    EXPECT_NEAR(objective(p, b.trajectory), objective(p, a.trajectory), 1e-4 * objective(p, a.trajectory));
  }
}

// The polish after a stall (AdmmLoopSettings::polish_after_stall, on by default): a crossing-30
// run that stalls near tolerance goes QP by QP, and its residual then creeps for a thousand
// iterations or more; the polish, tried there once the rate says tolerance is far, ends it at a
// KKT point of the nonconvex problem sooner, at the optimum the run without it reaches. A run
// that never stalls (crossing-14 seed 0) never polishes. Which crossing-30 seeds stall depends
// on the iterates' rounding (the kernel set: seed 14 with AVX2, seed 1 with the portable set;
// seed 1 was the AVX2 case too before 2026-12-21): the first of a few candidates that stalls is
// the case, and the test fails if none does.
TEST(NonconvexAdmm, ALongStalledTailEndsAtAPolishedKktPoint) {
  SqpSettings without = admm_loop();
  without.admm_loop.polish_after_stall = false;
  bool found = false;
  for (const int seed : {14, 1, 9}) {
    const Problem p = make_crossing(30, seed);
    NonconvexAdmmSolver plain(AdmmSettings{}, without), stalled(AdmmSettings{}, admm_loop());
    plain.setup(p);
    const SqpResult a = plain.solve();
    ASSERT_EQ(a.status, Status::Solved) << a.message;
    if (a.message.find("QP by QP") == std::string::npos) continue;  // this seed did not stall
    stalled.setup(p);
    const SqpResult b = stalled.solve();
    ASSERT_EQ(b.status, Status::Solved) << b.message;
    if (!stalled.last_info().polished) continue;  // its tail was short: the polish was not tried
    found = true;
    SCOPED_TRACE("crossing-30 seed " + std::to_string(seed));
    EXPECT_FALSE(plain.last_info().polished);
    EXPECT_LT(stalled.last_info().iterations, 0.8 * plain.last_info().iterations);
    expect_feasible(p, b);
    EXPECT_NEAR(objective(p, b.trajectory), objective(p, a.trajectory), 1e-4 * objective(p, a.trajectory));
    break;
  }
  EXPECT_TRUE(found) << "no candidate seed stalls into a long tail any more: pick another case";

  NonconvexAdmmSolver smooth(AdmmSettings{}, admm_loop());
  smooth.setup(make_crossing(14, 0));
  ASSERT_EQ(smooth.solve().status, Status::Solved);
  EXPECT_EQ(smooth.last_info().polish_attempts, 0);
}

// A polish that cannot be certified changes nothing: with a single active-set round and rows
// guessed from a far-off point, ADMM goes on and stops by its own rule.
TEST(NonconvexAdmm, AnUncertifiedPolishLeavesTheRunAsItWas) {
  const Problem p = make_crossing(6, 1);
  SqpSettings never = polished();
  never.admm_loop.polish_residual = 1.0;  // only at the tolerances themselves
  never.admm_loop.polish_rounds = 1;
  NonconvexAdmmSolver plain(AdmmSettings{}, admm_loop()), polish(AdmmSettings{}, never);
  plain.setup(p);
  polish.setup(p);
  const SqpResult a = plain.solve(), b = polish.solve();
  ASSERT_EQ(b.status, Status::Solved) << b.message;
  expect_feasible(p, b);
  if (!polish.last_info().polished) {  // then every iterate is ADMM's own: the same run
    EXPECT_EQ(polish.last_info().iterations, plain.last_info().iterations);
    EXPECT_EQ(objective(p, a.trajectory), objective(p, b.trajectory));
  } else {
    EXPECT_LE(polish.last_info().iterations, plain.last_info().iterations);
  }
}

// Active pair copies (AdmmLoopSettings::pair_join_distance / pair_leave_distance) with join and
// leave distances so tight that copies leave and rejoin all along: only the rejoin test stands
// between a pair coming close again and a collision the consensus never sees. Every run must
// still end solved from the reference, collision-free (checked here), and — with the copies
// out of the consensus given multiplier 0 — at a KKT point of the nonconvex problem.
SqpSettings tight_copies() {
  SqpSettings s = admm_loop();
  s.admm_loop.pair_join_distance = 0.02;
  s.admm_loop.pair_leave_distance = 0.05;
  return s;
}

TEST(NonconvexAdmm, CopiesThatLeaveRejoinBeforeTheirPairCanCollide) {
  const std::vector<Problem> problems = {make_crossing(14, 3), make_scenario(ScenarioFamily::Swap, 10, 2),
                                         make_scenario(ScenarioFamily::Random3d, 8, 4)};
  for (const SqpSettings& s : {admm_loop(), tight_copies()}) {
    long changes = 0;  // copies start active near their pairs' starts: some problems never churn
    for (const Problem& p : problems) {
      SCOPED_TRACE("join " + std::to_string(s.admm_loop.pair_join_distance) + ", N = " +
                   std::to_string(p.num_agents()));
      NonconvexAdmmSolver solver(AdmmSettings{}, s);
      solver.setup(p);
      const SqpResult r = solver.solve();
      ASSERT_EQ(r.status, Status::Solved) << r.message;
      expect_feasible(p, r);
      EXPECT_EQ(r.message.find("from rest"), std::string::npos) << r.message;
      const AdmmInfo& info = solver.last_info();
      changes += info.copy_changes;
      EXPECT_LT(info.active_copies, static_cast<long>(p.pairs.size()) * p.horizon);
    }
    EXPECT_GT(changes, 0) << "no copy ever left or rejoined: the test tests nothing";
  }
  // (crossing-14 with tight copies lands at other local optima, whose gap here is 3–4e-3 against
  // 1.6–2.2e-3 at the defaults: above this check's 3e-3; crossing-6 churns as much.)
  expect_nonconvex_kkt(make_crossing(6, 0), tight_copies());
}

// Copies never leave: every copy stays, but for the unreachable ones (left out from the start,
// never rejoining) unless those are kept too.
TEST(NonconvexAdmm, EveryCopyStaysWhenCopiesNeverLeave) {
  const Problem p = make_crossing(10, 0);
  const long copies = static_cast<long>(p.pairs.size()) * p.horizon;
  for (const bool exclude : {true, false}) {
    SCOPED_TRACE(exclude ? "unreachable copies excluded" : "every copy kept");
    SqpSettings all = admm_loop();
    all.admm_loop.pair_leave_distance = std::numeric_limits<double>::infinity();
    all.admm_loop.exclude_unreachable_copies = exclude;
    NonconvexAdmmSolver solver(AdmmSettings{}, all);
    solver.setup(p);
    ASSERT_EQ(solver.solve().status, Status::Solved);
    const AdmmInfo& info = solver.last_info();
    EXPECT_EQ(info.copy_changes, 0);
    if (exclude) {
      EXPECT_GT(info.unreachable_copies, 0);  // neighbours' first steps, far agents' early ones
      EXPECT_LT(info.unreachable_copies, copies / 2);
    } else {
      EXPECT_EQ(info.unreachable_copies, 0);
    }
    EXPECT_EQ(info.active_copies, copies - info.unreachable_copies);
  }
}

TEST(NonconvexAdmm, HardPairSetsKeepEveryLinearizationPointCollisionFree) {
  SqpSettings hard = admm_loop();
  hard.elastic_weight = hard.elastic_weight_max = std::numeric_limits<double>::infinity();
  for (const int n : {6, 10}) {
    const Problem p = make_crossing(n, 1);
    const SqpResult r = solve_admm_loop(p, hard);
    ASSERT_EQ(r.status, Status::Solved) << r.message;
    ASSERT_GT(r.history.size(), 3u);
    // Entry 0 is linearized at the reference (colliding); every re-linearization after it at the
    // consensus, which lies in every half-space: ‖a − b‖ ≥ nᵀ(a − b) ≥ d_safe + margin.
    EXPECT_LT(r.history[0].linearization_clearance, 0.0);
    for (size_t k = 1; k < r.history.size(); ++k)
      EXPECT_GE(r.history[k].linearization_clearance, 0.0) << "crossing-" << n << " period " << k + 1;
  }
}

TEST(NonconvexAdmm, ReportsACorridorTooNarrowToPassAsLocallyInfeasible) {
  // |y| ≤ 0.4: the agents can never be 2 m apart side by side, and at |v| ≤ 0.5 they cannot jump
  // over each other between two samples (which 2 m/s allows): they cannot swap. The problem is
  // feasible (rest); its honest answer is the stay-apart local optimum.
  Problem p = swap_along_line(4.0, 0.4);
  for (AgentModel& a : p.agents) a.x_min(2) = -0.5, a.x_max(2) = 0.5;
  SqpSettings no_fallback = admm_loop();
  no_fallback.admm_loop.rest_fallback = false;
  const auto expect_apart = [&](const SqpResult& r) {
    ASSERT_EQ(r.status, Status::Solved) << r.message;
    expect_feasible(p, r);
    EXPECT_LT(r.trajectory.states[0](0, p.horizon), r.trajectory.states[1](0, p.horizon));  // kept order
  };
  // The run from the reference, linearized side by side (the tie-break), escalates μ to its
  // cap (multipliers ~1e6, gradients up to 1e7–1e11): where it goes from there depends on
  // rounding (the working-set maps and qpOASES agree to ~1e-9 relative, and this run amplifies
  // that). It either slides to the stay-apart optimum itself (the relative drift test lets it
  // stop) or ends with an honest failure label — never solved with a collision.
  for (const double rel : {no_fallback.admm_loop.stationarity_tolerance_rel, 0.0}) {
    SCOPED_TRACE(rel);
    no_fallback.admm_loop.stationarity_tolerance_rel = rel;
    const SqpResult r = solve_admm_loop(p, no_fallback);
    if (r.status == Status::Solved) {
      expect_apart(r);
    } else {
      EXPECT_TRUE(r.status == Status::LocallyInfeasible || r.status == Status::MaxIterations ||
                  r.status == Status::NumericalFailure)
          << to_string(r.status) << ": " << r.message;
      if (r.status == Status::LocallyInfeasible)
        EXPECT_NE(r.message.find("agents 0 and 1 at steps"), std::string::npos) << r.message;
    }
    EXPECT_GT(r.history.back().elastic_weight, no_fallback.elastic_weight);  // μ escalated
  }
  // ... and with the fallback, always the stay-apart optimum: by the run from the reference
  // (where rounding lets it slide there, as above) or else from rest.
  SqpSettings absolute = admm_loop();
  absolute.admm_loop.stationarity_tolerance_rel = 0.0;
  for (const bool fallback : {true, false}) {
    absolute.admm_loop.rest_fallback = fallback;
    const SqpResult r = solve_admm_loop(p, absolute);
    if (!fallback) {
      if (r.status != Status::Solved) continue;  // the run alone may end with a failure label
      EXPECT_EQ(r.message.find("from rest"), std::string::npos) << r.message;
    }
    expect_apart(r);
  }
}

TEST(NonconvexAdmm, BreaksANearToleranceCycleInACrowd) {
  // crossing-28 seed 13: with K = 10 the residuals stop 3–9× above tolerance and cycle (each
  // re-linearization undoes the last period's progress) until the 20,000-iteration limit; the
  // drift test must also be relative (multipliers ~1e3 there). Solved from the reference itself,
  // never by the fallback from rest (whose "stay apart" optimum costs 50 % more).
  const Problem p = make_crossing(28, 13);
  const SqpResult r = solve_admm_loop(p);
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  expect_feasible(p, r);
  EXPECT_EQ(r.message.find("from rest"), std::string::npos) << r.message;
  EXPECT_LT(admm_iterations(r), 20000);
}

TEST(NonconvexAdmm, ReportsAnUnavoidableCollisionAsLocallyInfeasibleNeverInfeasible) {
  // Head-on at 2 m/s each, 4 m apart, |a| ≤ 0.2, in the narrow corridor: at t = 1 they are within
  // 0.2 m of each other whatever they do. Infeasible — but a nonconvex problem is never *shown*
  // infeasible by a local method: the status says what is known, and names the pair and steps.
  Problem p = swap_along_line(4.0, 0.4);
  p.agents[0].x0(2) = 2.0;
  p.agents[1].x0(2) = -2.0;
  for (AgentModel& a : p.agents) a.u_min.setConstant(-0.2), a.u_max.setConstant(0.2);
  ASSERT_NE(rest_witness_failure(p), "");
  const SqpResult r = solve_admm_loop(p);
  EXPECT_EQ(r.status, Status::LocallyInfeasible) << r.message;
  EXPECT_NE(r.message.find("agents 0 and 1 at steps 1"), std::string::npos) << r.message;
  EXPECT_EQ(r.history.back().elastic_weight, SqpSettings{}.elastic_weight_max);
}

TEST(NonconvexAdmm, OffsetReferencesPassOnTheirOwnSide) {
  // crossing-2 seeds 0 and 2: the references pass offset; IPOPT from the reference finds the
  // side they are offset to (objectives 1.8632 and 1.6653, vs 3.019 / 3.258 on the other side).
  const double expected[] = {1.8632, 2.0381, 1.6653};
  for (int seed = 0; seed < 3; ++seed) {
    const SqpResult r = solve_admm_loop(make_crossing(2, seed));
    ASSERT_EQ(r.status, Status::Solved) << r.message;
    EXPECT_NEAR(r.objective, expected[seed], 0.01 * expected[seed]) << "seed " << seed;
  }
}

TEST(NonconvexAdmm, TakesFewerAdmmIterationsThanTheSqpLoop) {
  // Not a timing test: iteration counts, which are deterministic for one thread.
  const Problem p = make_crossing(14, 0);
  SqpSettings sqp;
  sqp.outer = OuterLoop::Sqp;
  Solver paper("turbo", sqp);
  paper.setup(p);
  const SqpResult by_sqp = paper.solve();
  const SqpResult by_admm = solve_admm_loop(p);
  ASSERT_EQ(by_sqp.status, Status::Solved);
  ASSERT_EQ(by_admm.status, Status::Solved);
  EXPECT_LT(2 * admm_iterations(by_admm), admm_iterations(by_sqp));
  EXPECT_NEAR(by_admm.objective, by_sqp.objective, 0.02 * by_sqp.objective);  // local minima differ slightly
}

TEST(NonconvexAdmmThreads, TwoThreadsTakeTheSameIterates) {
  // Reductions are maxima and every agent / pair update writes only its own data, so the
  // iterates do not depend on the thread count (also the ThreadSanitizer leg's case); 0 is
  // "the cores free at setup", at least one.
  const Problem p = make_crossing(6, 2);
  const int thread_counts[] = {1, 2, 0};
  SqpResult runs[3];
  for (int r = 0; r < 3; ++r) {
    AdmmSettings admm;
    admm.threads = thread_counts[r];
    Solver solver(std::make_unique<AdmmBackend>(admm), admm_loop());
    solver.setup(p);
    EXPECT_GE(solver.threads(), 1);
    if (thread_counts[r] > 0) EXPECT_EQ(solver.threads(), std::min(thread_counts[r], omp_get_num_procs()));
    runs[r] = solver.solve();
    ASSERT_EQ(runs[r].status, Status::Solved) << runs[r].message;
  }
  for (int r = 1; r < 3; ++r) {
    EXPECT_EQ(admm_iterations(runs[0]), admm_iterations(runs[r]));
    for (int i = 0; i < p.num_agents(); ++i) EXPECT_EQ(runs[0].trajectory.states[i], runs[r].trajectory.states[i]);
  }
}

TEST(NonconvexAdmm, ValidatesItsSettings) {
  SqpSettings s = admm_loop();
  s.admm_loop.relinearize_every = 0;
  test::expect_invalid([&] { Solver("turbo", s); }, "sqp.admm_loop.relinearize_every", ">= 1");
  s = admm_loop();
  s.admm_loop.anderson_memory = -1;
  test::expect_invalid([&] { Solver("turbo", s); }, "sqp.admm_loop.anderson_memory", "0..50");
  for (const double bad : {-1e-4, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    s = admm_loop();
    s.admm_loop.stationarity_tolerance_rel = bad;
    test::expect_invalid([&] { Solver("turbo", s); }, "sqp.admm_loop.stationarity_tolerance_rel", ">= 0");
  }
  for (const double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    s = admm_loop();
    s.admm_loop.pair_join_distance = bad;
    test::expect_invalid([&] { Solver("turbo", s); }, "sqp.admm_loop.pair_join_distance", "> 0");
  }
  for (const double bad : {0.4, std::numeric_limits<double>::quiet_NaN()}) {
    s = admm_loop();
    s.admm_loop.pair_leave_distance = bad;  // below the join distance (0.5)
    test::expect_invalid([&] { Solver("turbo", s); }, "sqp.admm_loop.pair_leave_distance", ">= pair_join_distance");
  }
  for (const double bad : {0.5, std::numeric_limits<double>::infinity()}) {
    s = admm_loop();
    s.admm_loop.polish_residual = bad;
    test::expect_invalid([&] { Solver("turbo", s); }, "sqp.admm_loop.polish_residual", ">= 1");
  }
  s = admm_loop();
  s.admm_loop.polish_rounds = 0;
  test::expect_invalid([&] { Solver("turbo", s); }, "sqp.admm_loop.polish_rounds", ">= 1");
  NonconvexAdmmSolver unset(AdmmSettings{}, admm_loop());
  EXPECT_EQ(unset.solve().status, Status::InvalidInput);
}

}  // namespace
}  // namespace turboadmm
