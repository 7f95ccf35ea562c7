// Elastic pair rows (docs/design.md §2.2): the slack layout of the centralized QP, the same
// solution as the hard QP where that is feasible, feasibility where it is not, and the SQP
// loop's weight escalation ending in solved or locally_infeasible, for every centralized backend.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const char* const kCentralized[] = {"osqp", "proxqp", "piqp", "qpoases", "hpipm"};

// Two agents swapping along the x axis, `distance` apart, at rest (the crossing's double
// integrators: d_safe 2, |a| ≤ 1, |v| ≤ 2, T 20 unless changed).
Problem swap_on_line(double distance, CrossingOptions options = {}) {
  options.circle_radius = distance / 2;
  options.perturbation = 0.0;
  return make_crossing(2, 0, options);
}

// The swap 6 m apart on a line the agents cannot leave (y = 0), and with |v| ≤ 1 they cannot
// jump past each other between two steps either (that takes a relative move of 2·d_safe = 4 m).
Problem swap_in_one_dimension() {
  CrossingOptions slow;
  slow.velocity_bound = 1.0;
  Problem p = swap_on_line(6.0, slow);
  for (auto& a : p.agents) {
    a.x_min(1) = a.x_max(1) = a.x0(1) = 0.0;  // y = 0 exactly (sin π is not)
    a.reference.row(1).setZero();
  }
  return p;
}

Linearization with_weight(Linearization lin, double weight) {
  lin.elastic_weight = weight;
  return lin;
}

SqpResult sqp(const Problem& p, const std::string& backend, SqpSettings settings = {}) {
  SqpSolver solver(make_backend(backend), settings);
  solver.setup(p);
  return solver.solve();
}

double max_slack(const Problem& p, const QpSolveResult& r) {
  const int rows = QpLayout(p).num_pair_rows();
  return r.primal.size() > QpLayout(p).num_agent_variables() ? r.primal.tail(rows).maxCoeff() : 0.0;
}

TEST(ElasticQp, LayoutAddsOneSlackPerPairRowAfterTheAgents) {
  const Problem p = make_crossing(3, 1);
  const Linearization hard = test::first_linearization(p);
  CentralizedQpBuilder builder(p);
  const SparseQP hard_qp = builder.update(hard);
  const QpLayout hard_layout = builder.layout();
  EXPECT_FALSE(hard_layout.is_elastic());
  EXPECT_EQ(hard_layout.num_variables(), hard_layout.num_agent_variables());  // the paper's counts

  const SparseQP& qp = builder.update(with_weight(hard, 250.0));
  const QpLayout& layout = builder.layout();
  ASSERT_TRUE(layout.is_elastic());
  EXPECT_EQ(builder.revision(), 1);
  EXPECT_EQ(layout.num_variables(), hard_layout.num_variables() + layout.num_pair_rows());
  const Matrix A(qp.A);
  for (int e = 0; e < static_cast<int>(p.pairs.size()); ++e)
    for (int t = 1; t <= p.horizon; ++t) {
      const int s = layout.slack_index(e, t), row = layout.pair_row(e, t);
      EXPECT_GE(s, layout.num_agent_variables());
      EXPECT_EQ(A.col(s).cwiseAbs().sum(), 1.0);  // in its own pair row only, coefficient +1
      EXPECT_EQ(A(row, s), 1.0);
      EXPECT_EQ(qp.q(s), 250.0);
      EXPECT_EQ(qp.var_lower(s), 0.0);
      EXPECT_EQ(qp.var_upper(s), kInf);
      EXPECT_EQ(Matrix(qp.P).col(s).cwiseAbs().sum(), 0.0);  // linear penalty only
    }
  // The agents' part is the hard QP.
  const int n = layout.num_agent_variables();
  EXPECT_EQ(A.leftCols(n), Matrix(hard_qp.A));
  EXPECT_EQ(qp.q.head(n), hard_qp.q);

  // A new weight rewrites q in place; back to hard rows gives today's QP again.
  EXPECT_EQ(builder.update(with_weight(hard, 2500.0)).q.tail(layout.num_pair_rows()).minCoeff(), 2500.0);
  EXPECT_EQ(builder.revision(), 1);
  const SparseQP& back = builder.update(hard);
  EXPECT_EQ(builder.revision(), 2);
  EXPECT_EQ(Matrix(back.A), Matrix(hard_qp.A));
  EXPECT_EQ(back.q, hard_qp.q);
  EXPECT_EQ(back.var_lower, hard_qp.var_lower);
}

TEST(ElasticQp, PackGivesTheSlacksTheirShortfall) {
  const Problem p = swap_on_line(2.2);
  CentralizedQpBuilder builder(p);
  const SparseQP& qp = builder.update(with_weight(test::first_linearization(p), 100.0));
  const Vector z = builder.pack(reference_trajectory(p));
  const Vector Az = qp.A * z;
  const QpLayout& layout = builder.layout();
  EXPECT_GT(z.tail(layout.num_pair_rows()).maxCoeff(), 0.5);  // the references collide
  for (int t = 1; t <= p.horizon; ++t) EXPECT_GE(Az(layout.pair_row(0, t)), qp.row_lower(layout.pair_row(0, t)) - 1e-12);
}

class ElasticBackend : public ::testing::TestWithParam<const char*> {};

TEST_P(ElasticBackend, LargeWeightGivesTheHardSolutionWhereItIsFeasible) {
  const Problem p = make_crossing(4, 0);
  const Linearization hard = test::first_linearization(p);
  const Trajectory ref = reference_trajectory(p);
  auto backend = make_backend(GetParam());
  backend->setup(p);
  const QpSolveResult a = backend->solve(hard, ref);
  ASSERT_EQ(a.info.status, Status::Solved) << a.info.solver_status;
  const QpLayout layout(p);
  const double largest_pair_multiplier = a.row_duals.tail(layout.num_pair_rows()).cwiseAbs().maxCoeff();
  ASSERT_GT(largest_pair_multiplier, 1e-3);  // pair rows active: not vacuous
  const double weight = 10.0 * largest_pair_multiplier;  // exact penalty: above every multiplier

  const Linearization elastic = with_weight(hard, weight);
  const QpSolveResult b = backend->solve(elastic, ref);  // same backend: the structure changes
  ASSERT_EQ(b.info.status, Status::Solved) << b.info.solver_status;
  ASSERT_EQ(b.primal.size(), layout.num_agent_variables() + layout.num_pair_rows());
  EXPECT_LE(max_slack(p, b), 1e-5);
  EXPECT_LT((b.primal.head(layout.num_agent_variables()) - a.primal).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_NEAR(b.info.objective, a.info.objective, 1e-5 * std::abs(a.info.objective));
  if (std::string(GetParam()) != "osqp") test::expect_kkt(build_centralized_qp(p, elastic), b);  // OSQP: loose eps

  // And back to hard rows on the same backend: the first answer again.
  const QpSolveResult c = backend->solve(hard, ref);
  ASSERT_EQ(c.info.status, Status::Solved) << c.info.solver_status;
  EXPECT_EQ(c.primal.size(), layout.num_agent_variables());
  EXPECT_NEAR(c.info.objective, a.info.objective, 1e-5 * std::abs(a.info.objective));
}

TEST_P(ElasticBackend, FirstQpOfTheTightSwapIsFeasibleOnlyWhenElastic) {
  // 2.2 m apart with |a| ≤ 1: the tie-broken half-spaces ask for a sideways gap of 2 m at t = 1,
  // out of reach. Hard rows: infeasible (OSQP proves it); elastic: solved, with slack left.
  const Problem p = swap_on_line(2.2);
  const Linearization hard = test::first_linearization(p);
  const Trajectory ref = reference_trajectory(p);
  auto osqp = make_backend("osqp");
  osqp->setup(p);
  EXPECT_EQ(osqp->solve(hard, ref).info.status, Status::PrimalInfeasible);

  auto backend = make_backend(GetParam());
  backend->setup(p);
  const QpSolveResult r = backend->solve(with_weight(hard, 100.0), ref);
  ASSERT_EQ(r.info.status, Status::Solved) << r.info.solver_status;
  EXPECT_GT(max_slack(p, r), 0.1);
  EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-6);
}

TEST_P(ElasticBackend, TightSwapSolvesThroughTheSqpLoopCollisionFree) {
  const Problem p = swap_on_line(2.2);
  const SqpResult r = sqp(p, GetParam());
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_GE(min_separation(p, r.trajectory).distance, p.d_safe - 1e-6);
  EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-6);
  EXPECT_LE(bound_violation(p, r.trajectory), 1e-4);
  ASSERT_FALSE(r.history.empty());
  EXPECT_EQ(r.history.front().elastic_weight, SqpSettings{}.elastic_weight);

  // Slacks are zero at the solved point: the elastic QP linearized there needs none.
  auto backend = make_backend(GetParam());
  backend->setup(p);
  const QpSolveResult at_solution =
      backend->solve(with_weight(linearize_pairs(p, r.trajectory), r.history.back().elastic_weight), r.trajectory);
  ASSERT_EQ(at_solution.info.status, Status::Solved) << at_solution.info.solver_status;
  EXPECT_LE(max_slack(p, at_solution), 1e-5);
}

TEST_P(ElasticBackend, NarrowCorridorSwapSolves) {
  // |y| ≤ 0.25 leaves no room to pass side by side; the loop escalates μ once and the agents
  // pass between two steps (|v| ≤ 2: a relative move of 4 m per step). qpOASES needed its full
  // linear-independence test here (init failed without).
  Problem p = swap_on_line(6.0);
  for (auto& a : p.agents) {
    a.x_min(1) = -0.25;
    a.x_max(1) = 0.25;
  }
  const SqpResult r = sqp(p, GetParam());
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_GE(min_separation(p, r.trajectory).distance, p.d_safe - 1e-6);
  EXPECT_GT(r.history.back().elastic_weight, SqpSettings{}.elastic_weight);
}

// Dense qpOASES and ProxQP (its active-set LDLᵀ updates over the slack bounds) take 20–50 s
// per corridor-6 solve here; they get the corridor of 4 (which hard rows solve too) instead.
bool is_slow_on_corridor6(const std::string& backend) { return backend == "qpoases" || backend == "proxqp"; }

TEST_P(ElasticBackend, FeasibleStartsAreNeverReportedInfeasible) {
  // Hard rows fail all three at the first QP (primal_infeasible, or max_iterations for ProxQP);
  // the 10 m swap in T = 5 flips its normals between steps.
  CrossingOptions short_horizon;
  short_horizon.horizon = 5;
  short_horizon.d_safe = 1.0;
  const int corridor = is_slow_on_corridor6(GetParam()) ? 4 : 6;
  for (const Problem& p : {swap_on_line(10.0, short_horizon), make_scenario(ScenarioFamily::Corridor, corridor, 0),
                           make_scenario(ScenarioFamily::Corridor, corridor, 1)}) {
    ASSERT_EQ(rest_witness_failure(p), "");  // feasible: resting is a witness
    const SqpResult r = sqp(p, GetParam());
    EXPECT_NE(r.status, Status::PrimalInfeasible) << r.message;
    for (const auto& it : r.history) EXPECT_NE(it.qp.status, Status::PrimalInfeasible);
    EXPECT_EQ(r.status, Status::Solved) << p.num_agents() << " agents: " << r.message;
    if (r.status == Status::Solved) {
      EXPECT_GE(min_separation(p, r.trajectory).distance, p.d_safe - 1e-6);
      EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-6);
    }
  }
}

TEST(ElasticSqp, HardRowsFailTheCorridorOfSix) {
  // What the elastic rows fix: the same corridor with hard rows, OSQP at its first QP.
  SqpSettings hard;
  hard.elastic_weight = hard.elastic_weight_max = kInf;
  const SqpResult r = sqp(make_scenario(ScenarioFamily::Corridor, 6, 0), "osqp", hard);
  EXPECT_EQ(r.status, Status::PrimalInfeasible) << r.message;
}

INSTANTIATE_TEST_SUITE_P(Centralized, ElasticBackend, ::testing::ValuesIn(kCentralized),
                         [](const auto& info) { return std::string(info.param); });

TEST(ElasticSqp, HardRowsKeepThePapersLoop) {
  // elastic_weight = inf: no slacks, and the tight swap's first QP is infeasible as before.
  const Problem p = swap_on_line(2.2);
  SqpSettings hard;
  hard.elastic_weight = kInf;  // elastic_weight_max (1e6) is then not read
  const SqpResult r = sqp(p, "osqp", hard);
  EXPECT_EQ(r.status, Status::PrimalInfeasible);
  ASSERT_EQ(r.history.size(), 1u);
  EXPECT_EQ(r.history[0].elastic_weight, kInf);
  const SqpResult crossing = sqp(make_crossing(4, 0), "osqp", hard);
  ASSERT_EQ(crossing.status, Status::Solved) << crossing.message;
  for (const auto& it : crossing.history) EXPECT_EQ(it.elastic_weight, kInf);
}

TEST(ElasticSqp, AShortfallWithinQpAccuracyIsNeverLocallyInfeasible) {
  // A loose OSQP leaves collisions of ~3e-7 m, which collision_tolerance = 0 refuses. At the
  // largest weight that is the QP's accuracy, not slack: the loop goes on as with hard rows.
  SqpSettings exact;
  exact.collision_tolerance = 0.0;
  exact.max_iterations = 20;
  const SqpResult r = sqp(make_crossing(4, 0), "osqp:eps_abs=1e-2:eps_rel=0:polish=false", exact);
  EXPECT_EQ(r.status, Status::MaxIterations) << r.message;
  EXPECT_LT(r.min_separation.distance, 2.0);
  EXPECT_GT(r.min_separation.distance, 2.0 - 1e-4);
  EXPECT_EQ(r.history.back().elastic_weight, exact.elastic_weight_max);  // it did reach the cap
}

TEST(ElasticSqp, WeightsAreValidated) {
  SqpSettings s;
  s.elastic_weight = 1e3;
  s.elastic_weight_max = 1e2;
  test::expect_invalid([&] { s.validate(); }, "sqp.elastic_weight_max", ">= elastic_weight");
  s.elastic_weight = 0.0;
  test::expect_invalid([&] { s.validate(); }, "sqp.elastic_weight", "> 0");
  s.elastic_weight = 1e2;
  s.elastic_growth = 1.0;
  test::expect_invalid([&] { s.validate(); }, "sqp.elastic_growth", "> 1");
}

TEST(ElasticSqp, ElasticAndHardAgreeWhereHardSolves) {
  const Problem p = make_crossing(4, 0);
  SqpSettings hard;
  hard.elastic_weight = hard.elastic_weight_max = kInf;
  const SqpResult a = sqp(p, "osqp", hard), b = sqp(p, "osqp");
  ASSERT_EQ(a.status, Status::Solved) << a.message;
  ASSERT_EQ(b.status, Status::Solved) << b.message;
  EXPECT_NEAR(a.objective, b.objective, 1e-4 * std::abs(a.objective));
  for (int i = 0; i < p.num_agents(); ++i)
    EXPECT_LT((a.trajectory.states[i] - b.trajectory.states[i]).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(ElasticSqp, AgentsThatCannotPassEndLocallyInfeasibleNamingThePair) {
  const Problem p = swap_in_one_dimension();
  ASSERT_EQ(rest_witness_failure(p), "");  // feasible (stay apart), but not near the references
  SqpSettings settings;
  settings.max_iterations = 100;
  for (const char* backend : kCentralized) {
    SCOPED_TRACE(backend);
    const SqpResult r = sqp(p, backend, settings);
    EXPECT_EQ(r.status, Status::LocallyInfeasible) << r.message;
    EXPECT_NE(r.message.find("agents 0 and 1 at steps"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("d_safe 2"), std::string::npos) << r.message;
    EXPECT_LT(r.min_separation.distance, p.d_safe - 1e-6);
    // The escalation 100 → 1e3 → … → 1e6, never down, ending at the cap.
    std::vector<double> weights;
    for (const auto& it : r.history)
      if (weights.empty() || it.elastic_weight != weights.back()) weights.push_back(it.elastic_weight);
    EXPECT_EQ(weights, (std::vector<double>{1e2, 1e3, 1e4, 1e5, 1e6}));
  }
}

}  // namespace
}  // namespace turboadmm
