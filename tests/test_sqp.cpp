// SQP on crossing-2/4/6 with the centralized backends (OSQP, ProxQP, PIQP), checked against
// facts that do not come from the solver: collision distances, dynamics, KKT residuals, the
// other solvers.
#include <cmath>
#include <sstream>

#include "qps_reader.hpp"
#include "test_helpers.hpp"

namespace turboadmm {
namespace {

struct Case {
  int agents;
  std::uint64_t seed;
};

class SqpCrossing : public ::testing::TestWithParam<Case> {};

SqpResult solve_with(const Problem& p, const std::string& backend) {
  SqpSolver solver(make_backend(backend));
  solver.setup(p);
  return solver.solve();
}

TEST_P(SqpCrossing, CentralizedBackendsSolveCollisionFreeAndAgree) {
  const Problem p = make_crossing(GetParam().agents, GetParam().seed);
  const SqpResult osqp = solve_with(p, "osqp");
  const SqpResult proxqp = solve_with(p, "proxqp");
  const SqpResult piqp = solve_with(p, "piqp");
  for (const SqpResult* r : {&osqp, &proxqp, &piqp}) {
    SCOPED_TRACE(r->backend);
    ASSERT_EQ(r->status, Status::Solved) << r->message;
    EXPECT_GE(r->min_separation.distance, p.d_safe - 1e-6);
    EXPECT_LE(r->dynamics_residual, 1e-8);
    EXPECT_LE(r->bound_violation, 1e-6);
    EXPECT_GE(r->iterations, 2);
    // Recompute what the result claims.
    EXPECT_DOUBLE_EQ(r->objective, objective(p, r->trajectory));
    EXPECT_DOUBLE_EQ(r->min_separation.distance, min_separation(p, r->trajectory).distance);
    ASSERT_EQ(r->history.size(), static_cast<std::size_t>(r->iterations));
    EXPECT_LT(r->history.back().objective_change, 1e-4);
    EXPECT_LE(r->history.back().max_violation, 1e-6);
  }
  EXPECT_NEAR(osqp.objective, proxqp.objective, 1e-4 * std::abs(proxqp.objective));
  EXPECT_NEAR(piqp.objective, proxqp.objective, 1e-4 * std::abs(proxqp.objective));
}

INSTANTIATE_TEST_SUITE_P(Crossing, SqpCrossing, ::testing::Values(Case{2, 0}, Case{4, 0}, Case{6, 0}, Case{4, 11}),
                         [](const auto& info) {
                           return "N" + std::to_string(info.param.agents) + "_seed" + std::to_string(info.param.seed);
                         });

TEST(SqpObjective, DecreasesAfterTheFirstIteration) {
  // After iteration 1 every iterate is feasible for the next QP, so exact solves never
  // increase the objective (up to solver tolerance).
  const SqpResult r = solve_with(make_crossing(4, 3), "proxqp");
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  for (std::size_t k = 2; k < r.history.size(); ++k)
    EXPECT_LE(r.history[k].objective, r.history[k - 1].objective * (1 + 1e-7)) << k;
}

class BackendKkt : public ::testing::TestWithParam<std::string> {};

TEST_P(BackendKkt, SolutionSatisfiesKktOfTheQp) {
  const Problem p = make_crossing(4, 5);
  // Linearize around a collision-free SQP solution to get a representative QP.
  const SqpResult sqp = solve_with(p, "proxqp");
  ASSERT_EQ(sqp.status, Status::Solved);
  const Linearization lin = linearize_pairs(p, sqp.trajectory);
  auto backend = make_backend(GetParam());
  backend->setup(p);
  const QpSolveResult r = backend->solve(lin, sqp.trajectory);
  ASSERT_EQ(r.info.status, Status::Solved) << r.info.solver_status;
  test::expect_kkt(build_centralized_qp(p, lin), r);
  // Some pair rows are active at an SQP fixed point: the check is not vacuous.
  EXPECT_GT(r.row_duals.tail(QpLayout(p).num_pair_rows()).cwiseAbs().maxCoeff(), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Backends, BackendKkt, ::testing::Values("osqp", "proxqp", "piqp", "qpoases"));

TEST(BackendAgreement, SameQpSameSolution) {
  const Problem p = make_crossing(6, 2);
  const Trajectory ref = reference_trajectory(p);
  LinearizationOptions first;
  first.tie_break_distance = p.d_safe;
  const Linearization lin = linearize_pairs(p, ref, first);
  auto osqp = make_backend("osqp");
  auto proxqp = make_backend("proxqp");
  osqp->setup(p);
  proxqp->setup(p);
  const QpSolveResult a = osqp->solve(lin, ref);
  const QpSolveResult b = proxqp->solve(lin, ref);
  ASSERT_EQ(a.info.status, Status::Solved);
  ASSERT_EQ(b.info.status, Status::Solved);
  // Strictly convex in the inputs, states fixed by dynamics: the solution is unique.
  EXPECT_LT((a.primal - b.primal).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_NEAR(a.info.objective, b.info.objective, 1e-6 * std::abs(b.info.objective));
}

TEST(QpoasesDense, SolvesTheFullSqpWhereItFitsAndRefusesLargerProblems) {
  const Problem p = make_crossing(4, 0);
  const SqpResult dense = solve_with(p, "qpoases");
  const SqpResult osqp = solve_with(p, "osqp");
  ASSERT_EQ(dense.status, Status::Solved) << dense.message;
  EXPECT_GE(dense.min_separation.distance, p.d_safe - 1e-6);
  EXPECT_NEAR(dense.objective, osqp.objective, 1e-5 * std::abs(osqp.objective));
  QpoasesSettings small;
  small.max_variables = 100;
  QpoasesBackend refusing(small);
  test::expect_invalid([&] { refusing.setup(p); }, "qpoases.max_variables", "480 variables");
}

TEST(SqpStatus, IterationLimitsAreNeverReportedSolved) {
  const Problem p = make_crossing(4, 0);
  SqpSettings one;
  one.max_iterations = 1;
  SqpSolver sqp(make_backend("osqp"), one);
  sqp.setup(p);
  const SqpResult r = sqp.solve();
  EXPECT_EQ(r.status, Status::MaxIterations);
  EXPECT_EQ(r.iterations, 1);

  OsqpSettings starved;
  starved.max_iterations = 3;
  starved.polish = false;
  SqpSolver qp_limited(std::make_unique<OsqpBackend>(starved));
  qp_limited.setup(p);
  const SqpResult q = qp_limited.solve();
  EXPECT_EQ(q.status, Status::MaxIterations);
  EXPECT_NE(q.message.find("QP of SQP iteration 1"), std::string::npos) << q.message;
}

TEST(SqpStatus, SolveBeforeSetupIsInvalidInput) {
  SqpSolver solver(make_backend("proxqp"));
  EXPECT_EQ(solver.solve().status, Status::InvalidInput);
}

TEST(SqpStatus, MalformedInitialGuessIsInvalidInput) {
  const Problem p = make_crossing(3, 0);
  SqpSolver solver(make_backend("osqp"));
  solver.setup(p);
  Trajectory guess = reference_trajectory(p);
  guess.inputs[1] = Matrix::Zero(2, 3);
  const SqpResult r = solver.solve(guess);
  EXPECT_EQ(r.status, Status::InvalidInput);
  EXPECT_NE(r.message.find("agent 1"), std::string::npos) << r.message;
  guess = reference_trajectory(p);
  guess.states[2](0, 4) = std::nan("");
  EXPECT_EQ(solver.solve(guess).status, Status::InvalidInput);
  // A valid guess (e.g. a previous solution) is accepted: the MPC warm-start path.
  const SqpResult first = solver.solve();
  ASSERT_EQ(first.status, Status::Solved);
  const SqpResult again = solver.solve(first.trajectory);
  EXPECT_EQ(again.status, Status::Solved) << again.message;
  EXPECT_LE(again.iterations, first.iterations);
}

TEST(QpsExport, CrossingQpRoundTripsExactly) {
  const Problem p = make_crossing(3, 4);
  const SparseQP qp = build_centralized_qp(p, linearize_pairs(p, reference_trajectory(p)));
  std::stringstream file;
  write_qps(qp, file, "CROSSING3");
  const SparseQP back = read_qps(file);
  EXPECT_EQ(Matrix(back.P), Matrix(qp.P));
  EXPECT_EQ(Matrix(back.A), Matrix(qp.A));
  EXPECT_EQ(back.q, qp.q);
  EXPECT_EQ(back.constant, qp.constant);
  EXPECT_EQ(back.row_lower, qp.row_lower);
  EXPECT_EQ(back.row_upper, qp.row_upper);
  EXPECT_EQ(back.var_lower, qp.var_lower);
  EXPECT_EQ(back.var_upper, qp.var_upper);
  EXPECT_EQ(back.var_names, qp.var_names);
  EXPECT_EQ(back.row_names, qp.row_names);
}

}  // namespace
}  // namespace turboadmm
