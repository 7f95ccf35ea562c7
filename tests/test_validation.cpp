// Every invalid input gives a clear error naming the agent and field.
#include <cmath>
#include <functional>
#include <limits>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::expect_invalid;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

Problem valid_problem() { return make_crossing(3, 7); }

void expect_problem_error(const std::function<void(Problem&)>& mutate, const std::string& field,
                          const std::string& text) {
  Problem p = valid_problem();
  mutate(p);
  expect_invalid([&] { validate(p); }, field, text);
}

TEST(Validation, CrossingScenarioIsValid) {
  for (int n : {1, 2, 6, 14, 20, 50}) EXPECT_NO_THROW(validate(make_crossing(n, 3))) << n;
}

TEST(Validation, ProblemLevelErrors) {
  expect_problem_error([](Problem& p) { p.agents.clear(); p.pairs.clear(); }, "agents", "no agents");
  expect_problem_error([](Problem& p) { p.horizon = 0; }, "horizon", ">= 1");
  expect_problem_error([](Problem& p) { p.d_safe = -1; }, "d_safe", "> 0");
  expect_problem_error([](Problem& p) { p.d_safe = kNaN; }, "d_safe", "finite");
}

TEST(Validation, DimensionMismatchNamesAgentAndField) {
  expect_problem_error([](Problem& p) { p.agents[1].A = Matrix::Identity(3, 3); }, "agents[1].B", "expected 3x2");
  expect_problem_error([](Problem& p) { p.agents[2].B = Matrix::Zero(4, 3); }, "agents[2].R", "expected 3x3");
  expect_problem_error([](Problem& p) { p.agents[0].Q = Matrix::Identity(3, 3); }, "agents[0].Q", "expected 4x4");
  expect_problem_error([](Problem& p) { p.agents[1].C = Matrix::Identity(3, 4); }, "agents[1].C", "expected 2x4");
  expect_problem_error([](Problem& p) { for (auto& a : p.agents) a.C = Matrix::Identity(4, 4); }, "agents[0].C",
                       "1-, 2- or 3-dimensional");
  expect_problem_error([](Problem& p) { p.agents[1].x0 = Vector::Zero(3); }, "agents[1].x0", "expected 4 entries");
  expect_problem_error([](Problem& p) { p.agents[2].u_max = Vector::Zero(1); }, "agents[2].u_max", "expected 2");
  expect_problem_error([](Problem& p) { p.agents[0].reference = Matrix::Zero(4, 20); }, "agents[0].reference",
                       "expected 4x21");
}

TEST(Validation, NanAndInf) {
  expect_problem_error([](Problem& p) { p.agents[1].A(0, 1) = kNaN; }, "agents[1].A", "(0, 1)");
  expect_problem_error([](Problem& p) { p.agents[0].Q(2, 2) = kInf; }, "agents[0].Q", "finite");
  expect_problem_error([](Problem& p) { p.agents[2].x0(0) = kInf; }, "agents[2].x0", "finite");
  expect_problem_error([](Problem& p) { p.agents[2].reference(1, 5) = kNaN; }, "agents[2].reference", "(1, 5)");
  expect_problem_error([](Problem& p) { p.agents[1].x_min(0) = kNaN; }, "agents[1].x_min", "NaN");
  expect_problem_error([](Problem& p) { p.agents[1].u_min(0) = kInf; }, "agents[1].u_min", "+inf");
}

TEST(Validation, InfiniteBoundsAreAllowed) {
  Problem p = valid_problem();
  p.agents[0].x_min.setConstant(-kInf);
  p.agents[0].x_max.setConstant(kInf);
  EXPECT_NO_THROW(validate(p));
}

TEST(Validation, CostMatrices) {
  expect_problem_error([](Problem& p) { p.agents[1].Q(0, 1) = 0.5; }, "agents[1].Q", "not symmetric");
  expect_problem_error([](Problem& p) { p.agents[2].Q_T(3, 3) = -1.0; }, "agents[2].Q_T", "not positive semidefinite");
  expect_problem_error([](Problem& p) { p.agents[0].R(1, 1) = 0.0; }, "agents[0].R", "not positive definite");
  expect_problem_error([](Problem& p) { p.agents[0].R << 1, 2, 2, 1; }, "agents[0].R", "not positive definite");
  Problem psd = valid_problem();
  psd.agents[0].Q.setZero();  // PSD, not PD: allowed
  EXPECT_NO_THROW(validate(psd));
}

TEST(Validation, BoxOrder) {
  expect_problem_error([](Problem& p) { p.agents[1].x_min(2) = 5.0; }, "agents[1].x_min", "lower bound 5 > upper");
  expect_problem_error([](Problem& p) { p.agents[0].u_max(0) = -3.0; }, "agents[0].u_min", "entry 0");
}

TEST(Validation, Pairs) {
  expect_problem_error([](Problem& p) { p.pairs.push_back({0, 1}); }, "pairs[3]", "duplicate");
  expect_problem_error([](Problem& p) { p.pairs[0] = {1, 1}; }, "pairs[0]", "0 <= i < j");
  expect_problem_error([](Problem& p) { p.pairs[2] = {0, 3}; }, "pairs[2]", "< 3");
}

TEST(Validation, InfeasibleStartNamesBothAgents) {
  expect_problem_error(
      [](Problem& p) { p.agents[2].x0.head(2) = p.agents[0].x0.head(2) + Eigen::Vector2d(1.0, 0.5); },
      "agents[2].x0", "agents 0 and 2 start 1.118");
  // Closer than d_safe but not a listed pair: allowed.
  Problem p = valid_problem();
  p.agents[2].x0.head(2) = p.agents[0].x0.head(2) + Eigen::Vector2d(1.0, 0.0);
  p.pairs = {{0, 1}, {1, 2}};
  EXPECT_NO_THROW(validate(p));
}

TEST(Validation, HeterogeneousAgentsAreAllowed) {
  Problem p = valid_problem();
  AgentModel& a = p.agents[1];  // a 1-input, 3-state agent with position = first two states
  a.A = Matrix::Identity(3, 3);
  a.B = Matrix::Ones(3, 1);
  a.C = Matrix::Zero(2, 3);
  a.C(0, 0) = a.C(1, 1) = 1.0;
  a.Q = a.Q_T = Matrix::Identity(3, 3);
  a.R = Matrix::Identity(1, 1);
  a.x_min = Vector::Constant(3, -kInf);
  a.x_max = Vector::Constant(3, kInf);
  a.u_min = Vector::Constant(1, -1);
  a.u_max = Vector::Constant(1, 1);
  a.x0 = Vector(3);
  a.x0 << p.agents[1].x0(0), p.agents[1].x0(1), 0.0;
  a.reference = a.x0.replicate(1, p.horizon + 1);
  EXPECT_NO_THROW(validate(p));
}

TEST(Validation, SolveReportsInvalidInputAsStatus) {
  Problem p = valid_problem();
  p.agents[1].R(0, 0) = -1.0;
  const SqpResult r = solve(p, "osqp");
  EXPECT_EQ(r.status, Status::InvalidInput);
  EXPECT_NE(r.message.find("agents[1].R"), std::string::npos) << r.message;
  EXPECT_EQ(solve(valid_problem(), "no-such-solver").status, Status::InvalidInput);
}

TEST(Validation, SqpAndBackendSettings) {
  SqpSettings s;
  s.max_iterations = 0;
  expect_invalid([&] { s.validate(); }, "sqp.max_iterations", ">= 1");
  expect_invalid([] { OsqpBackend(OsqpSettings{0.0, 0.0}); }, "osqp.eps_abs", "not both 0");
  ProxqpSettings ps;
  ps.eps_abs = -1;
  expect_invalid([&] { ProxqpBackend b(ps); }, "proxqp.eps_abs", "> 0");
  expect_invalid([] { make_backend("gurobi"); }, "solver", "unknown solver 'gurobi'");
}

TEST(Validation, StatusStrings) {
  EXPECT_STREQ(to_string(Status::Solved), "solved");
  EXPECT_STREQ(to_string(Status::PrimalInfeasible), "primal_infeasible");
  EXPECT_STREQ(to_string(Status::InvalidInput), "invalid_input");
}

}  // namespace
}  // namespace turboadmm
