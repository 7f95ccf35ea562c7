// TurboADMM against the centralized solvers on the same convexified QP, the ablation variants
// against each other, threads against one thread, and the failure paths.
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::first_linearization;

// Largest violation of that QP's constraints: half-space shortfall, boxes, dynamics.
double qp_violation(const Problem& p, const Linearization& lin, const Trajectory& traj) {
  double v = std::max(bound_violation(p, traj), dynamics_residual(p, traj));
  for (std::size_t e = 0; e < p.pairs.size(); ++e) {
    const AgentPair& pair = p.pairs[e];
    for (int t = 1; t <= p.horizon; ++t) {
      const Vector d = p.agents[pair.i].C * traj.states[pair.i].col(t) - p.agents[pair.j].C * traj.states[pair.j].col(t);
      v = std::max(v, p.d_safe - lin.normals[e].col(t - 1).dot(d));
    }
  }
  return v;
}

AdmmSettings with_variant(AdmmVariant v, int threads = 1) {
  AdmmSettings s;
  s.variant = v;
  s.threads = threads;
  return s;
}

QpSolveResult solve_once(QpBackend& backend, const Problem& p, const Linearization& lin) {
  backend.setup(p);
  return backend.solve(lin, reference_trajectory(p));
}

class AdmmVsCentralized : public ::testing::TestWithParam<int> {};

TEST_P(AdmmVsCentralized, SameQpSameOptimum) {
  const Problem p = make_crossing(GetParam(), 0);
  const Linearization lin = first_linearization(p);
  auto osqp = make_backend("osqp");
  const QpSolveResult ref = solve_once(*osqp, p, lin);
  ASSERT_EQ(ref.info.status, Status::Solved);
  AdmmBackend turbo(with_variant(AdmmVariant::Turbo));
  const QpSolveResult r = solve_once(turbo, p, lin);
  ASSERT_EQ(r.info.status, Status::Solved) << r.info.solver_status;
  const double f_ref = objective(p, ref.trajectory), f = objective(p, r.trajectory);
  EXPECT_LE(std::abs(f - f_ref), 1e-3 * std::abs(f_ref)) << f << " vs " << f_ref;
  EXPECT_LE(qp_violation(p, lin, r.trajectory), 1e-3);
  // The margin keeps every half-space, not only within 1e-3.
  EXPECT_LE(qp_violation(p, lin, r.trajectory), 1e-9);
  EXPECT_EQ(r.info.iterations, turbo.last_info().iterations);
  EXPECT_LE(turbo.last_info().primal_residual, turbo.last_info().primal_tolerance);
  EXPECT_LE(turbo.last_info().dual_residual, turbo.last_info().dual_tolerance);
}

INSTANTIATE_TEST_SUITE_P(Crossing, AdmmVsCentralized, ::testing::Values(2, 4, 6, 10, 14),
                         [](const auto& info) { return "N" + std::to_string(info.param); });

TEST(AdmmVariants, SameSolutionFewerQpIterations) {
  const Problem p = make_crossing(6, 0);
  const Linearization lin = first_linearization(p);
  AdmmSettings paper_turbo = with_variant(AdmmVariant::Turbo);
  paper_turbo.riccati_shortcut = false;
  std::vector<AdmmSettings> settings = {with_variant(AdmmVariant::Base), with_variant(AdmmVariant::Hotstart),
                                        paper_turbo, with_variant(AdmmVariant::Turbo)};
  std::vector<QpSolveResult> results;
  std::vector<AdmmInfo> infos;
  for (const AdmmSettings& s : settings) {
    AdmmBackend b(s);
    results.push_back(solve_once(b, p, lin));
    infos.push_back(b.last_info());
    ASSERT_EQ(results.back().info.status, Status::Solved) << b.name();
  }
  for (std::size_t k = 1; k < results.size(); ++k) {
    EXPECT_NEAR(objective(p, results[k].trajectory), objective(p, results[0].trajectory),
                1e-6 * objective(p, results[0].trajectory));
    for (int i = 0; i < p.num_agents(); ++i)
      EXPECT_LE((results[k].trajectory.states[i] - results[0].trajectory.states[i]).lpNorm<Eigen::Infinity>(), 1e-5);
    EXPECT_NEAR(infos[k].iterations, infos[0].iterations, 2);
  }
  EXPECT_GE(infos[0].qp_iterations, infos[1].qp_iterations);  // base ≥ hotstart
  EXPECT_GE(infos[1].qp_iterations, infos[2].qp_iterations);  // hotstart ≥ paper turbo
  EXPECT_GE(infos[2].qp_iterations, infos[3].qp_iterations);  // paper turbo ≥ turbo with shortcut
  EXPECT_GT(infos[0].qp_iterations, 2 * infos[1].qp_iterations);  // hotstart pays, visibly
  EXPECT_EQ(infos[2].riccati_solutions, 0);
}

TEST(AdmmVariants, SparseAndCondensedAgentQpsAgree) {
  const Problem p = make_crossing(4, 1);
  const Linearization lin = first_linearization(p);
  std::vector<QpSolveResult> results;
  for (AgentQpForm form : {AgentQpForm::Sparse, AgentQpForm::Condensed}) {
    AdmmSettings s;
    s.qp.form = form;
    AdmmBackend b(s);
    results.push_back(solve_once(b, p, lin));
    ASSERT_EQ(results.back().info.status, Status::Solved) << to_string(form);
  }
  for (int i = 0; i < p.num_agents(); ++i)
    EXPECT_LE((results[0].trajectory.states[i] - results[1].trajectory.states[i]).lpNorm<Eigen::Infinity>(), 1e-5);
  EXPECT_NEAR(objective(p, results[0].trajectory), objective(p, results[1].trajectory),
              1e-6 * objective(p, results[1].trajectory));
}

class AdmmSqp : public ::testing::TestWithParam<int> {};

TEST_P(AdmmSqp, FullSolveIsCollisionFree) {
  const Problem p = make_crossing(GetParam(), 0);
  SqpSolver solver(std::make_unique<AdmmBackend>());
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_GE(min_separation(p, r.trajectory).distance, p.d_safe);
  EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-9);
  EXPECT_LE(bound_violation(p, r.trajectory), 1e-9);
  EXPECT_EQ(r.backend, "turbo");
  for (const SqpIterationInfo& it : r.history) EXPECT_EQ(it.qp.hotstart_fallbacks, 0);
}

INSTANTIATE_TEST_SUITE_P(Crossing, AdmmSqp, ::testing::Values(2, 4, 6, 10, 14),
                         [](const auto& info) { return "N" + std::to_string(info.param); });

TEST(AdmmSqp, AgreesWithOsqpOnTheFullProblem) {
  const Problem p = make_crossing(4, 0);
  const SqpResult osqp = turboadmm::solve(p, "osqp");
  const SqpResult turbo = turboadmm::solve(p, "turbo");
  ASSERT_EQ(osqp.status, Status::Solved);
  ASSERT_EQ(turbo.status, Status::Solved);
  EXPECT_NEAR(turbo.objective, osqp.objective, 1e-3 * osqp.objective);
}

TEST(AdmmThreads, TwoThreadsGiveTheSameAnswer) {
  const Problem p = make_crossing(6, 2);
  SqpSolver one(std::make_unique<AdmmBackend>(with_variant(AdmmVariant::Turbo, 1)));
  SqpSolver two(std::make_unique<AdmmBackend>(with_variant(AdmmVariant::Turbo, 2)));
  one.setup(p);
  two.setup(p);
  const SqpResult a = one.solve(), b = two.solve();
  ASSERT_EQ(a.status, Status::Solved);
  ASSERT_EQ(b.status, Status::Solved);
  ASSERT_EQ(a.iterations, b.iterations);
  for (int k = 0; k < a.iterations; ++k) {
    EXPECT_EQ(a.history[k].qp.iterations, b.history[k].qp.iterations) << k;
    EXPECT_EQ(a.history[k].qp.inner_iterations, b.history[k].qp.inner_iterations) << k;
  }
  EXPECT_NEAR(a.objective, b.objective, 1e-9 * a.objective);
}

TEST(AdmmCarryOver, SecondSqpIterationStartsFromTheFirst) {
  const Problem p = make_crossing(4, 0);
  AdmmBackend turbo;
  const Linearization lin = first_linearization(p);
  const QpSolveResult first = solve_once(turbo, p, lin);
  ASSERT_EQ(first.info.status, Status::Solved);
  EXPECT_FALSE(turbo.last_info().carried_over);
  // Same QP again from its own solution: consensus and duals carry over, so it is done almost
  // at once (the first iterations only re-tighten the dual residual).
  const QpSolveResult again = turbo.solve(lin, first.trajectory);
  ASSERT_EQ(again.info.status, Status::Solved);
  EXPECT_TRUE(turbo.last_info().carried_over);
  EXPECT_LE(again.info.iterations, 5);
  EXPECT_LT(5 * again.info.iterations, first.info.iterations);
  // A different point is a fresh start.
  turbo.solve(lin, reference_trajectory(p));
  EXPECT_FALSE(turbo.last_info().carried_over);
}

TEST(AdmmFailures, ForcedHotstartFailureTakesTheFallback) {
  const Problem p = make_crossing(4, 0);
  const Linearization lin = first_linearization(p);
  AdmmSettings s = with_variant(AdmmVariant::Hotstart);
  AdmmBackend normal(s);
  s.qp.hotstart_max_iterations = 0;  // every hotstart fails at once
  AdmmBackend forced(s);
  const QpSolveResult a = solve_once(normal, p, lin), b = solve_once(forced, p, lin);
  ASSERT_EQ(a.info.status, Status::Solved);
  ASSERT_EQ(b.info.status, Status::Solved) << b.info.solver_status;
  EXPECT_EQ(normal.last_info().hotstart_fallbacks, 0);
  EXPECT_EQ(forced.last_info().hotstart_fallbacks, (forced.last_info().iterations - 1) * p.num_agents());
  EXPECT_EQ(b.info.hotstart_fallbacks, forced.last_info().hotstart_fallbacks);
  EXPECT_NEAR(objective(p, a.trajectory), objective(p, b.trajectory), 1e-6 * objective(p, a.trajectory));
}

TEST(AdmmFailures, IterationLimitIsAFailureNotASolution) {
  const Problem p = make_crossing(6, 0);
  AdmmSettings s;
  s.max_iterations = 3;
  SqpSolver solver(std::make_unique<AdmmBackend>(s));
  solver.setup(p);
  const SqpResult r = solver.solve();
  EXPECT_EQ(r.status, Status::MaxIterations);
  EXPECT_NE(r.message.find("ADMM iteration limit"), std::string::npos) << r.message;
  EXPECT_EQ(r.iterations, 1);
}

TEST(AdmmFailures, SolveBeforeSetupIsInvalidInput) {
  AdmmBackend b;
  const Problem p = make_crossing(2, 0);
  const QpSolveResult r = b.solve(first_linearization(p), reference_trajectory(p));
  EXPECT_EQ(r.info.status, Status::InvalidInput);
}

TEST(AdmmSettingsValidation, RejectsBadValues) {
  auto bad = [](auto change) {
    AdmmSettings s;
    change(s);
    return [s] { AdmmBackend b(s); };
  };
  test::expect_invalid(bad([](AdmmSettings& s) { s.rho = 0; }), "admm.rho", "> 0");
  test::expect_invalid(bad([](AdmmSettings& s) { s.rho = NAN; }), "admm.rho", "> 0");
  test::expect_invalid(bad([](AdmmSettings& s) { s.over_relaxation = 2.0; }), "admm.over_relaxation", "(0, 2)");
  test::expect_invalid(bad([](AdmmSettings& s) { s.threads = -1; }), "admm.threads", ">= 0");
  test::expect_invalid(bad([](AdmmSettings& s) { s.eps_abs = 0, s.eps_rel = 0; }), "admm.eps_abs", "both 0");
  test::expect_invalid(bad([](AdmmSettings& s) { s.qp.working_set_maps = 0; }), "admm.qp.working_set_maps", ">= 1");
  test::expect_invalid(bad([](AdmmSettings& s) { s.qp.predicted_working_sets = -1; }), "admm.qp.predicted_working_sets",
                       ">= 0");
  test::expect_invalid(bad([](AdmmSettings& s) { s.max_iterations = 0; }), "admm.max_iterations", ">= 1");
  test::expect_invalid(bad([](AdmmSettings& s) { s.collision_margin = INFINITY; }), "admm.collision_margin",
                       "finite");
  test::expect_invalid([] { admm_variant_from_string("fast"); }, "admm.variant", "unknown variant 'fast'");
  EXPECT_EQ(admm_variant_from_string("hotstart"), AdmmVariant::Hotstart);
  EXPECT_NEAR(AdmmSettings{}.margin(2), 2.0 * std::sqrt(2.0) * 1e-4, 1e-15);
  EXPECT_EQ(make_backend("base")->name(), "base");
}

TEST(PairProjection, HalfSpaceClosedForm) {
  Vector n(2), a(2), b(2);
  n << 1, 0;
  a << 0.2, 1.0;
  b << -0.3, 2.0;  // gap 0.5 < 2: each moves 0.75 along ±n
  project_half_space(n, 2.0, a, b);
  EXPECT_NEAR(a[0], 0.95, 1e-15);
  EXPECT_NEAR(b[0], -1.05, 1e-15);
  EXPECT_EQ(a[1], 1.0);
  EXPECT_EQ(b[1], 2.0);
  // Already inside: unchanged.
  project_half_space(n, 2.0, a, b);
  EXPECT_NEAR(a[0] - b[0], 2.0, 1e-15);
}

TEST(PairProjection, ExactKeepsTheMidpointAndDirection) {
  Vector n(2), a(2), b(2);
  n << 0, 1;
  a << 1.0, 0.0;
  b << 0.0, 0.0;
  project_exact(n, 2.0, a, b);
  EXPECT_NEAR((a - b).norm(), 2.0, 1e-15);
  EXPECT_NEAR(0.5 * (a + b)[0], 0.5, 1e-15);
  EXPECT_NEAR(a[1], 0.0, 1e-15);
  // Coincident copies take the normal.
  a << 1.0, 1.0;
  b << 1.0, 1.0;
  project_exact(n, 2.0, a, b);
  EXPECT_NEAR(a[1], 2.0, 1e-15);
  EXPECT_NEAR(b[1], 0.0, 1e-15);
}

// The pair step works on 1..3-D positions; a wider copy (possible through the public struct,
// without validate()) is refused instead of overrunning the step's fixed-size buffers.
TEST(PairConsensusUpdate, OneDimensionalStepAndTooManyDimensionsRefused) {
  PairConsensus pair;
  pair.resize(1, 1);
  const Matrix normal = Matrix::Ones(1, 1), pos_i = Matrix::Zero(1, 1), pos_j = Matrix::Constant(1, 1, 0.5);
  pair.update(normal, pos_i, pos_j, 2.0, 1.0, PairProjection::HalfSpace, true);
  EXPECT_NEAR(pair.a(0, 0) - pair.b(0, 0), 2.0, 1e-15);  // gap −0.5 raised to d = 2
  EXPECT_NEAR(pair.a(0, 0) + pair.b(0, 0), 0.5, 1e-15);  // around the midpoint
  pair.resize(4, 1);
  const Matrix normal4 = Matrix::Ones(4, 1), pos4 = Matrix::Zero(4, 1);
  EXPECT_THROW(pair.update(normal4, pos4, pos4, 2.0, 1.0, PairProjection::HalfSpace, true), InvalidInputError);
}

// The 2-D half-space step has its own vectorized code; it must equal, bit for bit, the general
// step on the same pair embedded in 3-D (third coordinate 0 everywhere: every operation on the
// first two is the same), over several steps with copies out of the consensus, elastic and hard
// rows, and the record of each stepped copy's state before and after.
TEST(PairConsensusUpdate, TwoDimensionalStepEqualsTheGeneralOneBitwise) {
  const int T = 20;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  const auto random = [&](int rows) { return Matrix(Matrix::NullaryExpr(rows, T, [&] { return normal(rng); })); };
  Matrix n2 = random(2);
  for (int t = 0; t < T; ++t) n2.col(t).normalize();
  std::vector<unsigned char> active(T, 1);
  for (int t : {0, 5, 6, 13}) active[t] = 0;
  const std::vector<StepRun> runs{{1, 4}, {7, 6}, {14, T - 14}};  // the active steps
  const int stepped = T - 4;
  const auto embed = [](const Matrix& m) {
    Matrix e = Matrix::Zero(3, m.cols());
    e.topRows(2) = m;
    return e;
  };
  PairConsensus flat, deep;
  flat.resize(2, T);
  deep.resize(3, T);
  for (const double max_move : {kHardPairSet, 0.05}) {
    for (int k = 0; k < 6; ++k) {
      const Matrix pi = random(2), pj = 0.3 * random(2);
      std::vector<double> before(8 * stepped), after(8 * stepped);
      const PairConsensus::StepRecord record{before.data(), after.data()};
      const Matrix a_before = flat.a, ya_before = flat.ya;
      flat.update(n2, pi, pj, 1.5, 1.8, PairProjection::HalfSpace, k % 2 == 0, max_move, &runs, &record);
      deep.update(embed(n2), embed(pi), embed(pj), 1.5, 1.8, PairProjection::HalfSpace, k % 2 == 0, max_move,
                  &runs);
      for (const auto& [f, d] : {std::pair{&flat.a, &deep.a}, {&flat.b, &deep.b}, {&flat.ya, &deep.ya},
                                 {&flat.yb, &deep.yb}}) {
        ASSERT_EQ(*f, d->topRows(2)) << "step " << k;
        ASSERT_TRUE(d->row(2).isZero(0.0));
      }
      EXPECT_EQ(flat.primal, deep.primal);
      EXPECT_EQ(flat.change, deep.change);
      EXPECT_EQ(flat.shortfall, deep.shortfall);
      if (k % 2 == 0) {
        EXPECT_EQ(flat.position, deep.position);
        EXPECT_EQ(flat.dual, deep.dual);
      }
      // The record: per run of active steps, the blocks a, b, y_a, y_b (2 × run length each).
      for (int t = 0, offset = 0; t < T;) {
        if (!active[t]) {
          ++t;
          continue;
        }
        int end = t;
        while (end < T && active[end]) ++end;
        const int len = 2 * (end - t);
        for (int s = t; s < end; ++s) {
          const int r = 2 * (s - t);
          EXPECT_EQ(before[offset + r], a_before(0, s));
          EXPECT_EQ(before[offset + 2 * len + r + 1], ya_before(1, s));
          EXPECT_EQ(after[offset + len + r], flat.b(0, s));
          EXPECT_EQ(after[offset + 3 * len + r + 1], flat.yb(1, s));
        }
        offset += 4 * len;
        t = end;
      }
    }
  }
  EXPECT_GT(flat.change, 0.0);
}

}  // namespace
}  // namespace turboadmm
