// Riccati (affine LQR) against qpOASES on the same agent QP, and against its own KKT
// conditions; the two qpOASES forms (sparse, condensed) against each other.
#include <random>
#include <set>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

// A crossing agent with ADMM-like stage Hessians Q + c·CᵀC and a random affine term.
struct AgentCase {
  AgentModel agent;
  int T = 20;
  std::vector<Matrix> H;
  Matrix h;
};

AgentCase make_case(bool unbounded, std::uint64_t seed) {
  AgentCase c;
  const Problem p = make_crossing(4, seed);
  c.agent = p.agents[1];
  c.T = p.horizon;
  if (unbounded) {
    const double inf = std::numeric_limits<double>::infinity();
    c.agent.x_min.setConstant(-inf);
    c.agent.x_max.setConstant(inf);
    c.agent.u_min.setConstant(-inf);
    c.agent.u_max.setConstant(inf);
  }
  const Matrix penalty = 15.0 * c.agent.C.transpose() * c.agent.C;
  c.H.assign(c.T, c.agent.Q + penalty);
  c.H.back() = c.agent.Q_T + penalty;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  c.h = Matrix::NullaryExpr(c.agent.state_dim(), c.T, [&] { return u(rng); });
  return c;
}

// The gradient in z order [u_0, x_1, …]: zero on inputs, h_t on x_t.
Vector gradient(const AgentCase& c) {
  const int n = c.agent.state_dim(), m = c.agent.input_dim();
  Vector g = Vector::Zero(c.T * (n + m));
  for (int t = 0; t < c.T; ++t) g.segment(t * (n + m) + m, n) = c.h.col(t);
  return g;
}

// The gradient of the working-set maps' model at parameter s (d × T, by columns): h_t = h0_t + P s_t.
Vector model_gradient(const AgentCase& c, const Matrix& h0, const Matrix& P, const Vector& s) {
  const Eigen::Index d = P.cols();
  AgentCase at = c;
  at.h = h0;
  for (int t = 0; t < c.T; ++t) at.h.col(t) += P * s.segment(t * d, d);
  return gradient(at);
}

TEST(Riccati, SatisfiesItsOwnKktConditions) {
  const AgentCase c = make_case(true, 1);
  const RiccatiRecursion lqr(c.agent.A, c.agent.B, c.agent.R, c.H);
  const RiccatiSolution s = lqr.solve(c.agent.x0, c.h);
  const Matrix &A = c.agent.A, &B = c.agent.B;
  for (int t = 0; t < c.T; ++t) {
    EXPECT_LE((s.states.col(t + 1) - A * s.states.col(t) - B * s.inputs.col(t)).norm(), 1e-10) << t;
    // ∂/∂u_t: R u_t + Bᵀ λ_t+1 = 0 (λ_t+1 is costates column t).
    EXPECT_LE((c.agent.R * s.inputs.col(t) + B.transpose() * s.costates.col(t)).norm(), 1e-9) << t;
    // ∂/∂x_t+1: H x + h − λ_t+1 + Aᵀ λ_t+2 = 0.
    Vector r = c.H[t] * s.states.col(t + 1) + c.h.col(t) - s.costates.col(t);
    if (t + 1 < c.T) r += A.transpose() * s.costates.col(t + 1);
    EXPECT_LE(r.norm(), 1e-9) << t;
  }
  EXPECT_EQ(s.states.col(0), c.agent.x0);
}

TEST(Riccati, EqualsQpoasesWithoutActiveBounds) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const AgentCase c = make_case(true, seed);
    const RiccatiRecursion lqr(c.agent.A, c.agent.B, c.agent.R, c.H);
    const RiccatiSolution s = lqr.solve(c.agent.x0, c.h);
    AgentQpOptions o;
    o.form = AgentQpForm::Sparse;
    AgentQp qp(c.agent, c.T, c.H, o);
    ASSERT_EQ(qp.solve_cold(gradient(c)).status, Status::Solved);
    Matrix X, U;
    qp.unpack(X, U);
    const double scale = std::max(1.0, s.states.lpNorm<Eigen::Infinity>());
    EXPECT_LE((X - s.states).lpNorm<Eigen::Infinity>(), 1e-8 * scale) << seed;
    EXPECT_LE((U - s.inputs).lpNorm<Eigen::Infinity>(), 1e-8 * scale) << seed;
    // Costates = qpOASES's multipliers of the dynamics rows x_t − A x_t−1 − B u_t−1 = 0
    // (qpOASES: H z + g = y_bounds + Eᵀ y_rows), row block t−1 for λ_t.
    const Vector y = qp.dual();
    const int nV = qp.num_variables(), n = c.agent.state_dim();
    const double lscale = std::max(1.0, s.costates.lpNorm<Eigen::Infinity>());
    for (int t = 0; t < c.T; ++t)
      EXPECT_LE((y.segment(nV + t * n, n) - s.costates.col(t)).lpNorm<Eigen::Infinity>(), 1e-8 * lscale) << t;
    EXPECT_LE(y.head(nV).lpNorm<Eigen::Infinity>(), 1e-12);  // no bound is active
  }
}

TEST(Riccati, GainsDoNotDependOnTheAffineTerm) {
  AgentCase c = make_case(true, 4);
  const RiccatiRecursion lqr(c.agent.A, c.agent.B, c.agent.R, c.H);
  const RiccatiSolution s1 = lqr.solve(c.agent.x0, c.h);
  // Linear in (x0, h): solving with 2h and 2x0 doubles everything.
  const RiccatiSolution s2 = lqr.solve(2.0 * c.agent.x0, 2.0 * c.h);
  EXPECT_LE((s2.states - 2.0 * s1.states).lpNorm<Eigen::Infinity>(), 1e-9 * s1.states.lpNorm<Eigen::Infinity>());
  EXPECT_LE((s2.costates - 2.0 * s1.costates).lpNorm<Eigen::Infinity>(),
            1e-9 * s1.costates.lpNorm<Eigen::Infinity>());
}

TEST(Riccati, RejectsBadShapes) {
  const AgentCase c = make_case(true, 1);
  test::expect_invalid([&] { RiccatiRecursion(c.agent.A, c.agent.B, c.agent.R, {}); }, "riccati.state_hessians",
                       "horizon");
  test::expect_invalid([&] { RiccatiRecursion(c.agent.A, c.agent.B, Matrix::Identity(3, 3), c.H); }, "riccati.R",
                       "m × m");
  const RiccatiRecursion lqr(c.agent.A, c.agent.B, c.agent.R, c.H);
  test::expect_invalid([&] { lqr.solve(c.agent.x0, Matrix::Zero(4, 3)); }, "riccati.h", "n × T");
}

TEST(AgentQp, SparseAndCondensedFormsAgreeWithActiveBounds) {
  const AgentCase c = make_case(false, 5);
  AgentQpOptions sparse_options, condensed_options;
  sparse_options.form = AgentQpForm::Sparse;
  condensed_options.form = AgentQpForm::Condensed;
  AgentQp sparse(c.agent, c.T, c.H, sparse_options), condensed(c.agent, c.T, c.H, condensed_options);
  const Vector g = gradient(c);
  ASSERT_EQ(sparse.solve_cold(g).status, Status::Solved);
  ASSERT_EQ(condensed.solve_cold(g).status, Status::Solved);
  EXPECT_LE((sparse.primal() - condensed.primal()).lpNorm<Eigen::Infinity>(), 1e-7);
  // The random gradient pushes the agent into its boxes: some bound must be active.
  const RiccatiSolution free = RiccatiRecursion(c.agent.A, c.agent.B, c.agent.R, c.H).solve(c.agent.x0, c.h);
  EXPECT_GT(free.inputs.cwiseAbs().maxCoeff(), 1.0 + 1e-3) << "test case does not activate any input bound";
  Matrix X, U;
  sparse.unpack(X, U);
  EXPECT_LE(U.cwiseAbs().maxCoeff(), 1.0 + 1e-9);
  EXPECT_LE(X.bottomRows(2).rightCols(c.T).cwiseAbs().maxCoeff(), 2.0 + 1e-9);
}

TEST(AgentQp, WarmStartAndHotstartReachTheColdSolution) {
  const AgentCase c = make_case(false, 6);
  for (AgentQpForm form : {AgentQpForm::Sparse, AgentQpForm::Condensed}) {
    SCOPED_TRACE(to_string(form));
    AgentQpOptions o;
    o.form = form;
    AgentQp cold(c.agent, c.T, c.H, o), warm(c.agent, c.T, c.H, o);
    const Vector g = gradient(c);
    ASSERT_EQ(cold.solve_cold(g).status, Status::Solved);
    const RiccatiSolution guess = RiccatiRecursion(c.agent.A, c.agent.B, c.agent.R, c.H).solve(c.agent.x0, c.h);
    ASSERT_EQ(warm.solve_warm(g, guess).status, Status::Solved);
    EXPECT_LE((cold.primal() - warm.primal()).lpNorm<Eigen::Infinity>(), 1e-7);
    // A nearby gradient: hotstart and a cold solve agree again.
    const Vector g2 = 1.05 * g;
    const AgentQpOutcome hot = warm.solve_hot(g2);
    ASSERT_EQ(hot.status, Status::Solved);
    EXPECT_FALSE(hot.fell_back);
    ASSERT_EQ(cold.solve_cold(g2).status, Status::Solved);
    EXPECT_LE((cold.primal() - warm.primal()).lpNorm<Eigen::Infinity>(), 1e-7);
  }
}

TEST(AgentQp, FailedHotstartFallsBackToInit) {
  const AgentCase c = make_case(false, 7);
  AgentQpOptions o;
  o.hotstart_max_iterations = 0;  // every hotstart runs out of iterations at once
  AgentQp qp(c.agent, c.T, c.H, o), reference(c.agent, c.T, c.H);
  const Vector g = gradient(c);
  ASSERT_EQ(qp.solve_hot(g).status, Status::Solved);  // first call: init()
  const AgentQpOutcome hot = qp.solve_hot(0.9 * g);
  ASSERT_EQ(hot.status, Status::Solved);
  EXPECT_TRUE(hot.fell_back);
  ASSERT_EQ(reference.solve_cold(0.9 * g).status, Status::Solved);
  EXPECT_LE((qp.primal() - reference.primal()).lpNorm<Eigen::Infinity>(), 1e-7);
}

TEST(AgentQp, InfeasibleBoxesAreReportedNotSolved) {
  AgentCase c = make_case(false, 8);
  c.agent.x_max.setConstant(-50.0);  // the start cannot reach the box in one step
  c.agent.x_min.setConstant(-60.0);
  AgentQp qp(c.agent, c.T, c.H);
  const AgentQpOutcome o = qp.solve_cold(gradient(c));
  EXPECT_NE(o.status, Status::Solved);
  EXPECT_FALSE(qpoases_message(o.qpoases_code).empty());
}

}  // namespace
}  // namespace turboadmm

namespace turboadmm {
namespace {

// The maps alone (no active-set steps, no dual method) reuse a kept working set or decline; with
// the dual method (the default) they answer even a reversed gradient, and still equal qpOASES.
void expect_reuse_exact_or_declined(bool maps_only) {
  const AgentCase c = make_case(false, 9);
  AgentQpOptions o;
  if (maps_only) {
    o.predicted_working_sets = 0;
    o.dual_active_set = false;
  }
  AgentQp qp(c.agent, c.T, c.H, o), reference(c.agent, c.T, c.H);
  const int n = c.agent.state_dim();
  // The gradient's model: h_t = 0 + I s_t, so s is the state gradient itself.
  qp.set_gradient_model(Matrix::Zero(n, c.T), Matrix::Identity(n, n));
  const Vector g = gradient(c);
  EXPECT_FALSE(reference.has_working_set());  // no gradient model: the maps can never answer
  EXPECT_TRUE(qp.has_working_set());
  // Before any qpOASES solve the maps start from the empty working set (the unconstrained
  // optimum) and take active-set steps: the answer is qpOASES's, or none.
  ASSERT_EQ(reference.solve_cold(g).status, Status::Solved);
  const AgentQpOutcome first = qp.solve_by_working_set(c.h.reshaped());
  if (first.status == Status::Solved)
    EXPECT_LE((qp.primal() - reference.primal()).lpNorm<Eigen::Infinity>(), 1e-8);
  else
    EXPECT_EQ(first.status, Status::Unsolved);
  ASSERT_EQ(qp.solve_cold(g).status, Status::Solved);
  ASSERT_TRUE(qp.has_working_set());
  int reused = 0, declined = 0;
  for (double scale : {1.0001, 1.001, 1.01, 1.1, 2.0, -1.0}) {
    const Vector g2 = scale * g;
    ASSERT_EQ(reference.solve_cold(g2).status, Status::Solved);
    const Matrix h2 = scale * c.h;
    const AgentQpOutcome out = qp.solve_by_working_set(h2.reshaped());
    if (out.status == Status::Solved) {
      ++reused;
      EXPECT_LE((qp.primal() - reference.primal()).lpNorm<Eigen::Infinity>(), 1e-8) << scale;
    } else {
      ++declined;
      EXPECT_EQ(out.status, Status::Unsolved) << scale;
    }
  }
  EXPECT_GE(reused, 1);  // small changes keep the working set
  if (maps_only)
    EXPECT_GE(declined, 1);  // a reversed gradient cannot
  else
    EXPECT_EQ(declined, 0);  // the dual method finds its working set
}

TEST(AgentQp, WorkingSetReuseIsExactOrDeclines) {
  expect_reuse_exact_or_declined(true);
  expect_reuse_exact_or_declined(false);
}

}  // namespace
}  // namespace turboadmm

namespace turboadmm {
namespace {

// The active pair copies change an agent's Hessian (ρCᵀC per copy at a step): the QP with the
// new Hessian, started from the old working set, is the QP built anew and solved cold.
// An agent QP built from a twin (the same A, B, R and state Hessians: identical agents) is the
// same QP as one built alone, for an agent of its own x0 and boxes; a would-be twin whose
// Hessians differ is not used. Both by qpOASES and by the working-set maps.
TEST(AgentQp, ATwinsHessianGivesTheSameQp) {
  const AgentCase c = make_case(false, 7);
  AgentCase other = make_case(false, 8);  // another crossing agent: the same model, its own x0
  other.agent = make_crossing(4, 8).agents[2];
  ASSERT_GT((other.agent.x0 - c.agent.x0).norm(), 1.0);
  std::vector<Matrix> H_different = c.H;
  H_different[4] *= 1.5;
  const AgentQp twin(c.agent, c.T, c.H, {});
  const std::vector<Matrix>* hessians[] = {&c.H, &H_different};
  for (const std::vector<Matrix>* H : hessians) {
    AgentQp alone(other.agent, other.T, *H, {}), copied(other.agent, other.T, *H, {}, &twin);
    const Vector g = gradient(other);
    ASSERT_EQ(alone.solve_cold(g).status, Status::Solved);
    ASSERT_EQ(copied.solve_cold(g).status, Status::Solved);
    EXPECT_LE((alone.primal() - copied.primal()).lpNorm<Eigen::Infinity>(), 1e-12);
    // The maps (H⁻¹ copied too) answer alike at a nearby parameter.
    const Matrix h0 = other.h, P = 15.0 * other.agent.C.transpose();
    alone.set_gradient_model(h0, P);
    copied.set_gradient_model(h0, P);
    const Vector s = Vector::Constant(2 * other.T, 0.01);
    const AgentQpOutcome a = alone.solve_by_working_set(s), b = copied.solve_by_working_set(s);
    EXPECT_EQ(a.status, b.status);
    if (a.status == Status::Solved) EXPECT_LE((alone.primal() - copied.primal()).lpNorm<Eigen::Infinity>(), 1e-12);
  }
}

TEST(AgentQp, ChangedHessiansGiveTheFreshQpsSolution) {
  const AgentCase c = make_case(false, 10);
  const Vector g = gradient(c);
  std::vector<Matrix> H2 = c.H;
  const Matrix CtC = c.agent.C.transpose() * c.agent.C;
  for (int t = 3; t < 9; ++t) H2[t] -= 10.0 * CtC;  // two of three copies leave at steps 4..9
  H2[15] += 5.0 * CtC;                               // one joins at step 16
  for (AgentQpForm form : {AgentQpForm::Sparse, AgentQpForm::Condensed}) {
    SCOPED_TRACE(to_string(form));
    AgentQpOptions o;
    o.form = form;
    AgentQp changed(c.agent, c.T, c.H, o), fresh(c.agent, c.T, H2, o);
    EXPECT_FALSE(changed.has_kept_working_set());
    ASSERT_EQ(changed.solve_cold(g).status, Status::Solved);
    const Vector before = changed.primal();
    changed.change_state_hessians(c.agent, H2);
    ASSERT_TRUE(changed.has_kept_working_set());
    EXPECT_FALSE(changed.has_working_set());  // the reuse maps belonged to the old Hessian
    const Vector g2 = 1.02 * g;
    const AgentQpOutcome kept = changed.solve_from_kept_working_set(g2);
    ASSERT_EQ(kept.status, Status::Solved);
    EXPECT_FALSE(kept.fell_back);
    EXPECT_FALSE(changed.has_kept_working_set());  // used once
    const AgentQpOutcome cold = fresh.solve_cold(g2);
    ASSERT_EQ(cold.status, Status::Solved);
    // The two Hessians agree up to rounding (updated in place / built anew): relative 1e-9.
    const double scale = std::max(1.0, fresh.primal().lpNorm<Eigen::Infinity>());
    EXPECT_LE((changed.primal() - fresh.primal()).lpNorm<Eigen::Infinity>(), 1e-9 * scale);
    EXPECT_GT((changed.primal() - before).lpNorm<Eigen::Infinity>(), 1e-3);  // the change mattered
    EXPECT_LT(kept.iterations, cold.iterations);  // the kept working set was a head start
    // And the next hotstart continues from there.
    ASSERT_EQ(changed.solve_hot(g).status, Status::Solved);
    ASSERT_EQ(fresh.solve_cold(g).status, Status::Solved);
    EXPECT_LE((changed.primal() - fresh.primal()).lpNorm<Eigen::Infinity>(), 1e-9 * scale);
  }
}

// A long run of copy changes (the engine's period ends): each a low-rank change of the Hessian
// that the maps' inverse follows by the Woodbury identity, with a full refactorization every few
// changes and for changes of high rank. After every change the maps' answers (or qpOASES's, where
// they decline) equal the QP built anew with the current Hessians and solved cold (relative
// 1e-9), and the maps must answer after most changes (else this would test nothing).
TEST(AgentQp, MapsFollowManyHessianChanges) {
  const AgentCase c = make_case(false, 13);
  const int d = static_cast<int>(c.agent.C.rows());
  const double rho = 5.0;
  const Matrix CtC = rho * c.agent.C.transpose() * c.agent.C;
  const Matrix P = rho * c.agent.C.transpose();
  const Matrix h0 = 0.2 * c.h;
  AgentQp qp(c.agent, c.T, c.H);
  qp.set_gradient_model(h0, P);
  std::vector<int> degree(c.T, 3);  // make_case's 15 = 3 copies of ρ = 5 at every step
  std::mt19937_64 rng(13);
  std::uniform_int_distribution<int> step(0, c.T - 1), width(1, 3), wide(8, 16);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Vector direction = Vector::NullaryExpr(d * c.T, [&] { return noise(rng); });
  int answered_after_change = 0;
  for (int change = 0; change < 30; ++change) {
    // Copies leave or join at a few consecutive steps (every 7th change: many, a high rank).
    const int first = step(rng), count = change % 7 == 6 ? wide(rng) : width(rng);
    const int delta = (change % 2 == 0) ? -1 : 1;
    for (int t = first; t < std::min(c.T, first + count); ++t) degree[t] = std::clamp(degree[t] + delta, 0, 4);
    std::vector<Matrix> H(c.T);
    for (int t = 0; t < c.T; ++t) H[t] = (t + 1 == c.T ? c.agent.Q_T : c.agent.Q) + degree[t] * CtC;
    qp.change_state_hessians(c.agent, H);
    AgentQp fresh(c.agent, c.T, H);
    for (int k = 0; k < 3; ++k) {
      const Vector s = (0.5 + 0.3 * k) * std::sin(0.4 * change) * direction;
      const Vector g = model_gradient(c, h0, P, s);
      ASSERT_EQ(fresh.solve_cold(g).status, Status::Solved) << change;
      const AgentQpOutcome mapped = qp.solve_by_working_set(s);
      if (mapped.status == Status::Solved) {
        answered_after_change += k == 0 ? 1 : 0;
      } else if (qp.has_kept_working_set()) {
        ASSERT_EQ(qp.solve_from_kept_working_set(g).status, Status::Solved) << change;
      } else {
        ASSERT_EQ(qp.solve_hot(g).status, Status::Solved) << change;
      }
      const double scale = std::max(1.0, fresh.primal().lpNorm<Eigen::Infinity>());
      EXPECT_LE((qp.primal() - fresh.primal()).lpNorm<Eigen::Infinity>(), 1e-9 * scale) << change << " " << k;
    }
  }
  EXPECT_GE(answered_after_change, 15);
}

TEST(AgentQp, ChangedHessiansOfTheWrongCountAreRefused) {
  const AgentCase c = make_case(false, 11);
  AgentQp qp(c.agent, c.T, c.H);
  std::vector<Matrix> short_by_one(c.H.begin(), c.H.end() - 1);
  test::expect_invalid([&] { qp.change_state_hessians(c.agent, short_by_one); }, "agent_qp.state_hessians",
                       "one per step");
}

}  // namespace
}  // namespace turboadmm

namespace turboadmm {
namespace {

// The working-set maps against qpOASES, as the ADMM engine drives them: a parameter path s_k
// (the consensus sum) that sweeps the agent's input and velocity bounds in and out. At every
// step the maps either decline or answer with qpOASES's own solution of the same QP solved cold
// (relative 1e-9); where they decline, a qpOASES hotstart solves and its working set joins the
// maps. The path must make both happen, over several working sets.
// Run with and without the active-set steps on the maps (AgentQpOptions::predicted_working_sets)
// and the dual active-set method after them (dual_active_set): both may only replace qpOASES
// calls, never change an answer.
struct MapPathCounts {
  int by_map = 0, by_qpoases = 0, working_sets = 0, maps = 0;
};

MapPathCounts follow_map_path(int predicted_steps, bool dual) {
  const AgentCase c = make_case(false, 12);
  const int n = c.agent.state_dim(), d = static_cast<int>(c.agent.C.rows());
  const double rho = 5.0;
  const Matrix P = rho * c.agent.C.transpose();
  const Matrix h0 = 0.2 * c.h;
  AgentQpOptions o;
  o.predicted_working_sets = predicted_steps;
  o.dual_active_set = dual;
  AgentQp qp(c.agent, c.T, c.H, o), reference(c.agent, c.T, c.H);
  qp.set_gradient_model(h0, P);
  std::mt19937_64 rng(12);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Vector direction = Vector::NullaryExpr(d * c.T, [&] { return noise(rng); });
  MapPathCounts counts;
  std::set<std::vector<int>> working_sets;
  for (int k = 0; k < 120; ++k) {
    // A slow swing (the bounds come and go) plus small steps (the maps keep answering).
    const Vector s = 4.0 * std::sin(0.11 * k) * direction + 0.05 * std::cos(0.7 * k) * direction.reverse();
    const Vector g = model_gradient(c, h0, P, s);
    EXPECT_EQ(reference.solve_cold(g).status, Status::Solved) << k;
    const double scale = std::max(1.0, reference.primal().lpNorm<Eigen::Infinity>());
    const AgentQpOutcome mapped = qp.solve_by_working_set(s);
    if (mapped.status == Status::Solved) {
      ++counts.by_map;
      EXPECT_EQ(mapped.iterations, 0);
    } else {
      EXPECT_EQ(mapped.status, Status::Unsolved) << k;
      EXPECT_EQ(qp.solve_hot(g).status, Status::Solved) << k;
      ++counts.by_qpoases;
    }
    EXPECT_LE((qp.primal() - reference.primal()).lpNorm<Eigen::Infinity>(), 1e-9 * scale) << k;
    // The reference's active bounds (inputs at ±u_max, states at their boxes).
    std::vector<int> active;
    const Vector& z = reference.primal();
    const int m = c.agent.input_dim();
    for (int t = 0; t < c.T; ++t) {
      for (int j = 0; j < m; ++j)
        if (std::abs(std::abs(z[t * (n + m) + j]) - c.agent.u_max[j]) < 1e-7) active.push_back(t * 100 + j);
      for (int j = 0; j < n; ++j) {
        const double x = z[t * (n + m) + m + j];
        if (std::abs(x - c.agent.x_max[j]) < 1e-7 || std::abs(x - c.agent.x_min[j]) < 1e-7)
          active.push_back(t * 100 + 10 + j);
      }
    }
    working_sets.insert(active);
  }
  counts.working_sets = static_cast<int>(working_sets.size());
  counts.maps = qp.working_set_maps();
  return counts;
}

TEST(AgentQp, WorkingSetMapsEqualQpoasesAcrossWorkingSetChanges) {
  const MapPathCounts plain = follow_map_path(0, false), predicted = follow_map_path(8, false);
  const MapPathCounts dual = follow_map_path(0, true), both = follow_map_path(4, true);
  for (const MapPathCounts& c : {plain, predicted, dual, both}) {
    EXPECT_GE(c.by_map, 30);
    EXPECT_GE(c.working_sets, 5);  // the path does change the working set
    EXPECT_GE(c.maps, 2);
  }
  EXPECT_GE(plain.by_qpoases, 5);
  EXPECT_LT(predicted.by_qpoases, plain.by_qpoases);  // the active-set steps replaced qpOASES calls
  EXPECT_LT(dual.by_qpoases, plain.by_qpoases);       // and so did the dual method
  EXPECT_LE(both.by_qpoases, predicted.by_qpoases);
}

// Jumps instead of a path: each parameter a large random step from the last (a random walk with
// tight velocity boxes), so the active-set steps start far from the answer, join many bounds at
// once (dependent sets among them: velocity bounds at consecutive steps and the inputs between)
// and often cycle or run out. Whatever the maps return must be qpOASES's cold answer (relative
// 1e-9); where they decline, qpOASES solves. Without the dual active-set method both happen
// (42 by the maps, 108 by qpOASES when counted); with it, the maps answer every jump here (150:
// the dual method does not cycle), and still must equal qpOASES.
struct JumpCounts {
  int by_map = 0, by_qpoases = 0;
};

JumpCounts follow_jumps(bool dual) {
  AgentCase c = make_case(false, 14);
  c.agent.x_min.tail(2).setConstant(-0.6);  // velocity boxes that the jumps hit at many steps
  c.agent.x_max.tail(2).setConstant(0.6);
  const int d = static_cast<int>(c.agent.C.rows());
  const Matrix P = 5.0 * c.agent.C.transpose();
  const Matrix h0 = 0.2 * c.h;
  AgentQpOptions o;
  o.dual_active_set = dual;
  AgentQp qp(c.agent, c.T, c.H, o), reference(c.agent, c.T, c.H);
  qp.set_gradient_model(h0, P);
  std::mt19937_64 rng(14);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> size(0.0, 2.0);
  JumpCounts counts;
  Vector s = Vector::Zero(d * c.T);
  for (int k = 0; k < 150; ++k) {
    s = 0.7 * s + size(rng) * Vector(Vector::NullaryExpr(d * c.T, [&] { return noise(rng); }));
    const Vector g = model_gradient(c, h0, P, s);
    EXPECT_EQ(reference.solve_cold(g).status, Status::Solved) << k;
    const AgentQpOutcome mapped = qp.solve_by_working_set(s);
    if (mapped.status == Status::Solved) {
      ++counts.by_map;
    } else {
      EXPECT_EQ(mapped.status, Status::Unsolved) << k;
      EXPECT_EQ(qp.solve_hot(g).status, Status::Solved) << k;
      ++counts.by_qpoases;
    }
    const double scale = std::max(1.0, reference.primal().lpNorm<Eigen::Infinity>());
    EXPECT_LE((qp.primal() - reference.primal()).lpNorm<Eigen::Infinity>(), 1e-9 * scale) << k;
  }
  return counts;
}

TEST(AgentQp, WorkingSetMapsEqualQpoasesAfterJumps) {
  const JumpCounts steps_only = follow_jumps(false), dual = follow_jumps(true);
  EXPECT_GE(steps_only.by_map, 20);
  EXPECT_GE(steps_only.by_qpoases, 20);
  EXPECT_GE(dual.by_map, 140);  // every jump, bar the odd one the certificate's rounding refuses
  EXPECT_LT(dual.by_qpoases, steps_only.by_qpoases);
}

}  // namespace
}  // namespace turboadmm
