// HPIPM (OCP QP form, stacked state) on the centralized convexified QP: the same optimum as
// OSQP, KKT of the centralized QP with the multipliers mapped back (kkt.hpp signs), full SQP
// runs per HPIPM mode, the formulation switches, and settings validation.
#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::first_linearization;

HpipmSettings with_mode(HpipmMode mode) {
  HpipmSettings s;
  s.mode = mode;
  return s;
}

// HPIPM against OSQP on one QP, and HPIPM's answer against the KKT conditions of that QP.
void expect_same_qp_solution(const Problem& p, const Linearization& lin, HpipmSettings settings = {}) {
  const Trajectory ref = reference_trajectory(p);
  auto osqp = make_backend("osqp");
  osqp->setup(p);
  const QpSolveResult a = osqp->solve(lin, ref);
  HpipmBackend hpipm(settings);
  hpipm.setup(p);
  const QpSolveResult b = hpipm.solve(lin, ref);
  ASSERT_EQ(a.info.status, Status::Solved) << a.info.solver_status;
  ASSERT_EQ(b.info.status, Status::Solved) << b.info.solver_status;
  EXPECT_NE(b.info.solver_status.find("SUCCESS"), std::string::npos) << b.info.solver_status;
  EXPECT_GT(b.info.iterations, 0);
  EXPECT_LE(b.info.dual_residual, settings.tol_stat);
  EXPECT_LE(b.info.primal_residual, std::max(settings.tol_eq, settings.tol_ineq));

  // Strictly convex in the inputs, states fixed by dynamics: the solution is unique.
  EXPECT_NEAR(b.info.objective, a.info.objective, 1e-6 * std::abs(a.info.objective));
  ASSERT_EQ(b.primal.size(), a.primal.size());
  EXPECT_LT((b.primal - a.primal).cwiseAbs().maxCoeff(), 1e-4);

  const SparseQP qp = build_centralized_qp(p, lin);
  ASSERT_EQ(b.row_duals.size(), qp.num_rows());
  ASSERT_EQ(b.bound_duals.size(), qp.num_variables());
  test::expect_kkt(qp, b);
  // The trajectory is the primal, with x0 in front.
  EXPECT_LE(dynamics_residual(p, b.trajectory), 1e-8);
  // Not vacuous: pair rows and boxes are active at this QP's optimum, with nonzero multipliers.
  const QpLayout layout(p);
  EXPECT_GT(b.row_duals.tail(layout.num_pair_rows()).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_GT(b.bound_duals.cwiseAbs().maxCoeff(), 1e-3);
  // Same multipliers as OSQP's where they are unique enough to compare: the dynamics rows.
  EXPECT_LT((b.row_duals.head(layout.num_dynamics_rows()) - a.row_duals.head(layout.num_dynamics_rows()))
                .cwiseAbs()
                .maxCoeff(),
            1e-3 * std::max(1.0, a.row_duals.cwiseAbs().maxCoeff()));
}

class HpipmQp : public ::testing::TestWithParam<int> {};

TEST_P(HpipmQp, FirstSqpQpMatchesOsqpAndSatisfiesKkt) {
  const Problem p = make_crossing(GetParam(), 0);
  expect_same_qp_solution(p, first_linearization(p));
}

TEST_P(HpipmQp, InitialStateAsBoxGivesTheSameSolution) {
  // The other x_0 formulation: a stage-0 state box lbx = ubx = x0.
  const Problem p = make_crossing(GetParam(), 0);
  HpipmSettings s;
  s.eliminate_initial_state = false;
  expect_same_qp_solution(p, first_linearization(p), s);
}

INSTANTIATE_TEST_SUITE_P(Crossing, HpipmQp, ::testing::Values(2, 4),
                         [](const auto& info) { return "N" + std::to_string(info.param); });

TEST(HpipmQp, OneSidedAndInfiniteBoxesAreMasked) {
  // Infinite sides take HPIPM's box masks: a one-sided velocity box, no position box at all on
  // one agent, and a one-sided input box.
  Problem p = make_crossing(3, 1);
  const double inf = std::numeric_limits<double>::infinity();
  // Agent 0 starts at (9, 0) bound for (−9, 0): its reference needs vx ≈ −0.9, so a one-sided
  // vx ≥ −0.5 is active and puts multipliers on a state box.
  p.agents[0].x_min(2) = -0.5;
  p.agents[0].x_max(2) = inf;
  p.agents[1].x_min.head(2).setConstant(-inf);
  p.agents[1].x_max.head(2).setConstant(inf);
  p.agents[2].u_min(1) = -inf;  // ay ≤ 1 only
  const Linearization lin = first_linearization(p);
  expect_same_qp_solution(p, lin);
  HpipmBackend hpipm;
  hpipm.setup(p);
  const QpSolveResult r = hpipm.solve(lin, reference_trajectory(p));
  const QpLayout layout(p);
  double most_negative = 0.0;  // vx's lower side active: negative multipliers (kkt.hpp)
  for (int t = 1; t <= p.horizon; ++t) most_negative = std::min(most_negative, r.bound_duals(layout.state_index(0, t) + 2));
  EXPECT_LT(most_negative, -1e-3);
}

TEST(HpipmQp, HeterogeneousAgentsKeepTheirBlocks) {
  // Agent 1 becomes a single integrator (n = m = 2): stacked offsets differ per agent.
  Problem p = make_crossing(3, 2);
  AgentModel& a = p.agents[1];
  const Matrix ref = a.C * a.reference;
  const Vector p0 = a.C * a.x0;
  a.A = Matrix::Identity(2, 2);
  a.B = Matrix::Identity(2, 2);
  a.C = Matrix::Identity(2, 2);
  a.Q = Matrix::Identity(2, 2);
  a.Q_T = 10 * Matrix::Identity(2, 2);
  a.R = 0.1 * Matrix::Identity(2, 2);
  a.x_min = Vector::Constant(2, -10);
  a.x_max = Vector::Constant(2, 10);
  a.u_min = Vector::Constant(2, -2);
  a.u_max = Vector::Constant(2, 2);
  a.x0 = p0;
  a.reference = ref;
  validate(p);
  expect_same_qp_solution(p, first_linearization(p));
}

TEST(HpipmQp, SolutionAtAnSqpFixedPointSatisfiesKkt) {
  // As test_sqp's BackendKkt: a QP linearized around a converged SQP solution.
  const Problem p = make_crossing(4, 5);
  SqpSolver sqp(make_backend("osqp"));
  sqp.setup(p);
  const SqpResult solved = sqp.solve();
  ASSERT_EQ(solved.status, Status::Solved) << solved.message;
  expect_same_qp_solution(p, linearize_pairs(p, solved.trajectory));
}

TEST(HpipmQp, SolveBeforeSetupThrows) {
  HpipmBackend backend;
  EXPECT_THROW(backend.solve(Linearization{}, Trajectory{}), InvalidInputError);
}

SqpResult sqp_with(const Problem& p, std::unique_ptr<QpBackend> backend, SqpSettings settings = {}) {
  SqpSolver solver(std::move(backend), settings);
  solver.setup(p);
  return solver.solve();
}

void expect_solved_collision_free(const Problem& p, const SqpResult& r, const SqpResult& osqp) {
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_EQ(r.backend, "hpipm");
  EXPECT_GE(r.min_separation.distance, p.d_safe - 1e-6);
  EXPECT_LE(r.dynamics_residual, 1e-8);
  EXPECT_LE(r.bound_violation, 1e-6);
  EXPECT_DOUBLE_EQ(r.objective, objective(p, r.trajectory));
  EXPECT_DOUBLE_EQ(r.min_separation.distance, min_separation(p, r.trajectory).distance);
  ASSERT_EQ(osqp.status, Status::Solved) << osqp.message;
  EXPECT_NEAR(r.objective, osqp.objective, 1e-4 * std::abs(osqp.objective));
}

TEST(HpipmSqp, Crossing2SolvesCollisionFree) {
  const Problem p = make_crossing(2, 0);
  const SqpResult r = sqp_with(p, make_backend("hpipm"));
  expect_solved_collision_free(p, r, sqp_with(p, make_backend("osqp")));
  EXPECT_GE(r.iterations, 2);
  for (const auto& it : r.history) EXPECT_NE(it.qp.solver_status.find("SUCCESS"), std::string::npos);
}

TEST(HpipmSqp, WarmStartAndBoxedInitialStateAlsoSolveCrossing2) {
  const Problem p = make_crossing(2, 0);
  const SqpResult osqp = sqp_with(p, make_backend("osqp"));
  HpipmSettings warm;
  warm.warm_start = true;
  expect_solved_collision_free(p, sqp_with(p, std::make_unique<HpipmBackend>(warm)), osqp);
  HpipmSettings boxed;
  boxed.eliminate_initial_state = false;
  expect_solved_collision_free(p, sqp_with(p, std::make_unique<HpipmBackend>(boxed)), osqp);
}

// Full SQP per HPIPM mode on crossing-4/6 (seed 0), hard pair rows (the paper's loop), default
// settings otherwise. Measured with the casadi 3.8.2 wheel's HPIPM (GENERIC BLASFEO):
//   BALANCE, ROBUST: solved, same objective as OSQP;
//   SPEED: crossing-4 solved; crossing-6 MIN_STEP (step length below alpha_min, res_stat 0.65)
//          in SQP iteration 2 → numerical_failure. Fragile: with mu0 = 100 crossing-4 fails too
//          (MIN_STEP in iteration 5), and from crossing-10 on it fails in iteration 1;
//   SPEED_ABS: HPIPM says SUCCESS on its mean complementarity alone, but res_stat (~2e-6 and
//          ~4e-7) and the largest complementarity (~8e-7, ~3e-7) miss the 1e-8 tolerances →
//          inaccurate at iteration 1.
// With elastic rows (the SQP default) BALANCE and ROBUST solve both too; SPEED then fails
// crossing-4 as well (MIN_STEP in iteration 5) and SPEED_ABS ends MIN_STEP (test_elastic.cpp
// runs the default mode only).
// A failing mode must be reported as a failure: never "solved", never solved with a collision.
struct ModeCase {
  int agents;
  HpipmMode mode;
  bool solves;
};

void PrintTo(const ModeCase& c, std::ostream* os) {
  *os << "crossing-" << c.agents << ' ' << to_string(c.mode) << (c.solves ? " solves" : " fails");
}

class HpipmSqpModes : public ::testing::TestWithParam<ModeCase> {};

TEST_P(HpipmSqpModes, SolvesOrReportsFailure) {
  const ModeCase c = GetParam();
  const Problem p = make_crossing(c.agents, 0);
  SqpSettings hard;
  hard.elastic_weight = hard.elastic_weight_max = std::numeric_limits<double>::infinity();
  const SqpResult r = sqp_with(p, std::make_unique<HpipmBackend>(with_mode(c.mode)), hard);
  if (r.status == Status::Solved) EXPECT_GE(r.min_separation.distance, p.d_safe - 1e-6) << "solved with a collision";
  if (c.solves) {
    expect_solved_collision_free(p, r, sqp_with(p, make_backend("osqp"), hard));
  } else {
    EXPECT_NE(r.status, Status::Solved) << "mode " << to_string(c.mode) << " now solves: update the table above";
    EXPECT_NE(r.message.find("not solved by hpipm"), std::string::npos) << r.message;
    ASSERT_FALSE(r.history.empty());
    EXPECT_NE(r.history.back().qp.status, Status::Solved);
    EXPECT_NE(r.history.back().qp.solver_status.find(c.mode == HpipmMode::Speed ? "MIN_STEP" : "above tolerance"),
              std::string::npos)
        << r.history.back().qp.solver_status;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Crossing, HpipmSqpModes,
    ::testing::Values(ModeCase{4, HpipmMode::Balance, true}, ModeCase{4, HpipmMode::Robust, true},
                      ModeCase{4, HpipmMode::Speed, true}, ModeCase{4, HpipmMode::SpeedAbs, false},
                      ModeCase{6, HpipmMode::Balance, true}, ModeCase{6, HpipmMode::Robust, true},
                      ModeCase{6, HpipmMode::Speed, false}, ModeCase{6, HpipmMode::SpeedAbs, false}),
    [](const auto& info) { return "N" + std::to_string(info.param.agents) + "_" + to_string(info.param.mode); });

TEST(HpipmSettings, DefaultsAreValidAndNamed) {
  EXPECT_NO_THROW(HpipmSettings{}.validate());
  EXPECT_EQ(HpipmSettings{}.mode, HpipmMode::Balance);
  EXPECT_EQ(make_backend("hpipm")->name(), "hpipm");
  const auto names = backend_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "hpipm"), names.end());
  for (HpipmMode m : {HpipmMode::SpeedAbs, HpipmMode::Speed, HpipmMode::Balance, HpipmMode::Robust})
    EXPECT_EQ(hpipm_mode_from_string(to_string(m)), m);
}

TEST(HpipmSettings, BadValuesThrow) {
  using test::expect_invalid;
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  auto bad = [](auto change) {
    HpipmSettings s;
    change(s);
    return s;
  };
  expect_invalid([&] { bad([](HpipmSettings& s) { s.max_iterations = 0; }).validate(); }, "hpipm.max_iterations", ">= 1");
  expect_invalid([&] { bad([](HpipmSettings& s) { s.mu0 = 0.0; }).validate(); }, "hpipm.mu0", "> 0");
  expect_invalid([&] { bad([&](HpipmSettings& s) { s.mu0 = nan; }).validate(); }, "hpipm.mu0", "> 0");
  expect_invalid([&] { bad([&](HpipmSettings& s) { s.mu0 = inf; }).validate(); }, "hpipm.mu0", "finite");
  expect_invalid([&] { bad([](HpipmSettings& s) { s.tol_stat = 0.0; }).validate(); }, "hpipm.tol_stat", "> 0");
  expect_invalid([&] { bad([](HpipmSettings& s) { s.tol_eq = -1e-8; }).validate(); }, "hpipm.tol_eq", "> 0");
  expect_invalid([&] { bad([&](HpipmSettings& s) { s.tol_ineq = nan; }).validate(); }, "hpipm.tol_ineq", "> 0");
  expect_invalid([&] { bad([&](HpipmSettings& s) { s.tol_comp = inf; }).validate(); }, "hpipm.tol_comp", "finite");
  expect_invalid([&] { bad([](HpipmSettings& s) { s.mode = static_cast<HpipmMode>(7); }).validate(); }, "hpipm.mode",
                 "HpipmMode");
  expect_invalid([] { hpipm_mode_from_string("fast"); }, "hpipm.mode", "unknown mode 'fast'");
  // The constructor validates too.
  HpipmSettings s;
  s.max_iterations = -3;
  expect_invalid([&] { HpipmBackend backend(s); }, "hpipm.max_iterations", ">= 1");
}

}  // namespace
}  // namespace turboadmm
