// The centralized QP, entry by entry, on a case small enough to write down by hand.
#include <limits>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
Matrix Vector2d_diag(double a, double b) { return Eigen::Vector2d(a, b).asDiagonal(); }

// Two 1D double integrators (state = position, velocity; d_p = 1), T = 2.
Problem two_agents() {
  Problem p;
  p.horizon = 2;
  p.d_safe = 1.0;
  for (int k = 0; k < 2; ++k) {
    AgentModel a;
    a.A = (Matrix(2, 2) << 1, 1, 0, 1).finished();
    a.B = (Matrix(2, 1) << 0.5, 1).finished();
    a.C = (Matrix(1, 2) << 1, 0).finished();
    a.x_min = (Vector(2) << -10, -2).finished();
    a.x_max = (Vector(2) << 10, 2).finished();
    a.u_min = Vector::Constant(1, -1);
    a.u_max = Vector::Constant(1, 1);
    p.agents.push_back(a);
  }
  AgentModel& a0 = p.agents[0];
  a0.Q = Vector2d_diag(2.0, 0.5);
  a0.Q_T = Vector2d_diag(10.0, 1.0);
  a0.R = Matrix::Constant(1, 1, 0.3);
  a0.x0 = (Vector(2) << 0, 1).finished();
  a0.reference = (Matrix(2, 3) << 0, 1, 2, 1, 1, 1).finished();
  AgentModel& a1 = p.agents[1];
  a1.Q = Vector2d_diag(1.0, 1.0);
  a1.Q_T = Vector2d_diag(4.0, 2.0);
  a1.R = Matrix::Constant(1, 1, 0.7);
  a1.x0 = (Vector(2) << 5, -1).finished();
  a1.reference = (Matrix(2, 3) << 5, 4, 3, -1, -1, -1).finished();
  a1.x_max(1) = kInf;
  p.pairs = {{0, 1}};
  return p;
}

Linearization normals_minus_plus() {
  Linearization lin;
  lin.normals = {(Matrix(1, 2) << -1.0, 1.0).finished()};
  return lin;
}

TEST(QpAssembly, LayoutOfTwoAgents) {
  const QpLayout layout(two_agents());
  EXPECT_EQ(layout.num_variables(), 12);
  EXPECT_EQ(layout.num_dynamics_rows(), 8);
  EXPECT_EQ(layout.num_pair_rows(), 2);
  EXPECT_EQ(layout.input_index(0, 1), 3);
  EXPECT_EQ(layout.state_index(0, 2), 4);
  EXPECT_EQ(layout.state_index(1, 1), 7);
  EXPECT_EQ(layout.dynamics_row(1, 1), 6);
  EXPECT_EQ(layout.pair_row(0, 2), 9);
}

TEST(QpAssembly, MatricesEqualHandComputedOnes) {
  const Problem p = two_agents();
  const SparseQP qp = build_centralized_qp(p, normals_minus_plus());
  // Variables: agent 0 = [u0, x1p, x1v, u1, x2p, x2v], agent 1 = the same at +6.
  Matrix P = Matrix::Zero(12, 12);
  P.diagonal() << 0.3, 2, 0.5, 0.3, 10, 1, 0.7, 1, 1, 0.7, 4, 2;
  EXPECT_EQ(Matrix(qp.P), P);

  Vector q(12);
  // −Q r_1 and −Q_T r_2 per agent; inputs have no linear term.
  q << 0, -2 * 1, -0.5 * 1, 0, -10 * 2, -1 * 1, 0, -4, 1, 0, -4 * 3, -2 * -1;
  EXPECT_EQ(qp.q, q);
  // ½(x0 − r0)ᵀQ(x0 − r0) = 0 for both; ½ r1ᵀQ r1 + ½ r2ᵀQ_T r2.
  const double constant = 0.5 * (2 * 1 + 0.5 * 1) + 0.5 * (10 * 4 + 1) + 0.5 * (16 + 1) + 0.5 * (4 * 9 + 2 * 1);
  EXPECT_DOUBLE_EQ(qp.constant, constant);

  Matrix A = Matrix::Zero(10, 12);
  for (int agent = 0; agent < 2; ++agent) {
    const int c = 6 * agent, r = 4 * agent;
    A(r + 0, c + 1) = 1;  A(r + 0, c + 0) = -0.5;                 // x1p − 0.5 u0 = x0p + x0v
    A(r + 1, c + 2) = 1;  A(r + 1, c + 0) = -1;                   // x1v − u0 = x0v
    A(r + 2, c + 4) = 1;  A(r + 2, c + 1) = -1; A(r + 2, c + 2) = -1; A(r + 2, c + 3) = -0.5;
    A(r + 3, c + 5) = 1;  A(r + 3, c + 2) = -1; A(r + 3, c + 3) = -1;
  }
  A(8, 1) = -1; A(8, 7) = 1;    // n_1 = −1: −p_0,1 + p_1,1 ≥ 1
  A(9, 4) = 1;  A(9, 10) = -1;  // n_2 = +1
  EXPECT_EQ(Matrix(qp.A), A);

  Vector row_lower(10), row_upper(10);
  row_lower << 1, 1, 0, 0, 4, -1, 0, 0, 1, 1;
  row_upper << 1, 1, 0, 0, 4, -1, 0, 0, kInf, kInf;
  EXPECT_EQ(qp.row_lower, row_lower);
  EXPECT_EQ(qp.row_upper, row_upper);

  Vector var_lower(12), var_upper(12);
  var_lower << -1, -10, -2, -1, -10, -2, -1, -10, -2, -1, -10, -2;
  var_upper << 1, 10, 2, 1, 10, 2, 1, 10, kInf, 1, 10, kInf;
  EXPECT_EQ(qp.var_lower, var_lower);
  EXPECT_EQ(qp.var_upper, var_upper);
  EXPECT_EQ(qp.var_names[7], "a1_x1_0");
  EXPECT_EQ(qp.row_names[9], "pair_0_1_t2");
}

TEST(QpAssembly, UpdateKeepsPatternAndChangesOnlyPairRows) {
  const Problem p = make_crossing(4, 1);
  CentralizedQpBuilder builder(p);
  const SparseQP first = builder.update(linearize_pairs(p, reference_trajectory(p)));
  Trajectory other = reference_trajectory(p);
  for (std::size_t i = 0; i < other.states.size(); ++i)  // a different shift per agent changes the gaps
    other.states[i].row(0).array() += 0.3 * (i + 1.0) * Eigen::ArrayXd::LinSpaced(p.horizon + 1, 0, 1).transpose();
  const SparseQP& second = builder.update(linearize_pairs(p, other));
  ASSERT_EQ(first.A.nonZeros(), second.A.nonZeros());
  const Matrix diff = Matrix(first.A) - Matrix(second.A);
  const int dyn = QpLayout(p).num_dynamics_rows();
  EXPECT_EQ(diff.topRows(dyn).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(diff.bottomRows(diff.rows() - dyn).cwiseAbs().maxCoeff(), 1e-3);
  // And update() equals a fresh build.
  EXPECT_EQ(Matrix(second.A), Matrix(build_centralized_qp(p, linearize_pairs(p, other)).A));
}

TEST(QpAssembly, QpObjectiveAndDynamicsMatchTheProblem) {
  // Independent check: for random inputs, the rolled-out trajectory satisfies the QP's
  // equality rows and the QP objective equals the problem's objective.
  const Problem p = make_crossing(3, 5);
  CentralizedQpBuilder builder(p);
  const SparseQP& qp = builder.update(linearize_pairs(p, reference_trajectory(p)));
  std::vector<Matrix> inputs;
  for (const auto& a : p.agents) inputs.push_back(Matrix::Random(a.input_dim(), p.horizon));
  const Trajectory traj = rollout(p, inputs);
  const Vector z = builder.pack(traj);
  const int dyn = builder.layout().num_dynamics_rows();
  const Vector residual = (qp.A * z).head(dyn) - qp.row_lower.head(dyn);
  EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(qp.objective(z), objective(p, traj), 1e-9 * objective(p, traj));
  const Trajectory back = builder.unpack(z);
  for (int i = 0; i < p.num_agents(); ++i) {
    EXPECT_EQ(back.states[i], traj.states[i]);
    EXPECT_EQ(back.inputs[i], traj.inputs[i]);
  }
}

}  // namespace
}  // namespace turboadmm
