// Anderson acceleration by segments (src/nonconvex_admm/anderson.hpp, internal): on a linear
// contraction z ↦ M z + c it must beat the plain iteration by orders of magnitude, the result
// must not depend on how the state is cut into segments beyond rounding, and not at all on the
// order in which segments are absorbed (threads take them in any order).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <random>
#include <vector>

#include "nonconvex_admm/anderson.hpp"

namespace turboadmm::detail {
namespace {

struct LinearMap {
  Matrix M;
  Vector c, fixed_point;
  explicit LinearMap(int n) {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> normal;
    Matrix Q = Matrix::NullaryExpr(n, n, [&] { return normal(rng); });
    Q = Q.householderQr().householderQ();
    Vector eig(n);  // a slow contraction: eigenvalues spread over [0.5, 0.98]
    for (int i = 0; i < n; ++i) eig[i] = 0.5 + 0.48 * i / (n - 1);
    M = Q * eig.asDiagonal() * Q.transpose();
    c = Vector::NullaryExpr(n, [&] { return normal(rng); });
    fixed_point = (Matrix::Identity(n, n) - M).lu().solve(c);
  }
  Vector operator()(const Vector& z) const { return M * z + c; }
};

// Runs `iterations` accelerated steps from 0; segments are [bounds[s], bounds[s + 1]), absorbed
// in the given order. Returns the final z.
Vector accelerate(const LinearMap& T, int memory, int iterations, const std::vector<Eigen::Index>& bounds,
                  const std::vector<int>& order) {
  const Eigen::Index n = T.c.size();
  AndersonAccelerator aa(n, memory);
  const int segments = static_cast<int>(bounds.size()) - 1;
  std::vector<Vector> partial(segments, Vector(aa.partial_size()));
  Vector z = Vector::Zero(n), next(n);
  for (int k = 0; k < iterations; ++k) {
    aa.begin_step();
    const Vector tz = T(z);
    for (int s : order) aa.absorb(bounds[s], bounds[s + 1] - bounds[s], z.data() + bounds[s], tz.data() + bounds[s], partial[s].data());
    Vector sum = Vector::Zero(aa.partial_size());
    for (int s = 0; s < segments; ++s) sum += partial[s];
    aa.commit(sum.data());
    for (int s : order) aa.propose(bounds[s], bounds[s + 1] - bounds[s], tz.data() + bounds[s], next.data() + bounds[s]);
    z = next;
  }
  return z;
}

TEST(Anderson, BeatsThePlainIterationOnALinearContraction) {
  const LinearMap T(200);
  Vector plain = Vector::Zero(200);
  for (int k = 0; k < 60; ++k) plain = T(plain);
  const Vector fast = accelerate(T, 5, 60, {0, 200}, {0});
  const double plain_error = (plain - T.fixed_point).norm(), fast_error = (fast - T.fixed_point).norm();
  EXPECT_GT(plain_error, 1e-2 * T.fixed_point.norm());  // 0.98^60 ≈ 0.3: the plain iteration is far
  EXPECT_LT(fast_error, 1e-4 * plain_error);
}

TEST(Anderson, SegmentsChangeOnlyRoundingAndTheirOrderNothing) {
  const LinearMap T(200);
  const Vector whole = accelerate(T, 5, 40, {0, 200}, {0});
  const std::vector<Eigen::Index> bounds = {0, 17, 64, 65, 130, 200};
  const Vector cut = accelerate(T, 5, 40, bounds, {0, 1, 2, 3, 4});
  EXPECT_LT((cut - whole).norm(), 1e-9 * whole.norm());
  const Vector reversed = accelerate(T, 5, 40, bounds, {4, 3, 2, 1, 0});
  EXPECT_EQ(reversed, cut);  // bitwise: partial sums are added in segment order, whoever computed them
}

// Every proposal is type-II Anderson's, computed densely from the whole history: γ from the
// regularized normal equations of ‖g − ΔG γ‖, z⁺ = T z − ΔF γ. Memories below, at and above the
// columns the sweeps take at compile time (8), segments whose lengths leave lane remainders.
TEST(Anderson, EveryProposalIsTheDenseTypeTwoStep) {
  const LinearMap T(203);
  const std::vector<Eigen::Index> bounds = {0, 1, 38, 101, 102, 203};
  for (int memory : {1, 5, 8, 9, 13}) {
    SCOPED_TRACE(memory);
    AndersonAccelerator aa(203, memory);
    std::vector<Vector> partial(bounds.size() - 1, Vector(aa.partial_size()));
    std::vector<Vector> gs, tzs;
    Vector z = Vector::Zero(203), next(203);
    for (int k = 0; k < 25; ++k) {
      aa.begin_step();
      const Vector tz = T(z);
      for (size_t s = 0; s + 1 < bounds.size(); ++s)
        aa.absorb(bounds[s], bounds[s + 1] - bounds[s], z.data() + bounds[s], tz.data() + bounds[s],
                  partial[s].data());
      Vector sum = Vector::Zero(aa.partial_size());
      for (const Vector& p : partial) sum += p;
      EXPECT_NEAR(aa.commit(sum.data()), (tz - z).norm(), 1e-12 * (tz - z).norm());
      for (size_t s = 0; s + 1 < bounds.size(); ++s)
        aa.propose(bounds[s], bounds[s + 1] - bounds[s], tz.data() + bounds[s], next.data() + bounds[s]);
      gs.push_back(tz - z);
      tzs.push_back(tz);
      const int cols = std::min<int>(k, memory);
      Matrix dG(203, cols), dF(203, cols);
      for (int j = 0; j < cols; ++j) {
        dG.col(j) = gs[k - j] - gs[k - j - 1];
        dF.col(j) = tzs[k - j] - tzs[k - j - 1];
      }
      Vector expected = tz;
      // γ solves the regularized normal equations: computed in another order (the Gram matrix
      // updated step by step, sums in lanes), it agrees to about cond(A)·ε, and the proposal to
      // that times the extrapolation ‖ΔF‖‖γ‖.
      double tolerance = 1e-10 * tz.norm();
      if (cols > 0) {
        Matrix A = dG.transpose() * dG;
        A.diagonal().array() += 1e-10 * A.trace() + 1e-300;
        const Vector gamma = A.ldlt().solve(dG.transpose() * gs[k]);
        expected -= dF * gamma;
        const Eigen::SelfAdjointEigenSolver<Matrix> eig(A);
        const double condition = eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff();
        tolerance += 1e-14 * condition * (tz.norm() + dF.norm() * gamma.norm());
      }
      ASSERT_LT((next - expected).norm(), tolerance) << "step " << k;
      z = next;
    }
  }
}

TEST(Anderson, AResetForgetsTheHistory) {
  AndersonAccelerator aa(4, 3);
  Vector z = Vector::Ones(4), tz = 2 * z, partial(aa.partial_size());
  for (int k = 0; k < 3; ++k) {
    aa.begin_step();
    aa.absorb(0, 4, z.data(), tz.data(), partial.data());
    const double gap = tz[0] - 1.0;  // every entry of T z − z
    EXPECT_NEAR(aa.commit(partial.data()), 2.0 * gap, 1e-12);  // ‖T z − z‖ over 4 entries
    tz *= 1.5;
  }
  EXPECT_EQ(aa.columns(), 2);
  aa.reset();
  EXPECT_EQ(aa.columns(), 0);
  aa.begin_step();  // a step absorbed but not committed, then begin_step again: reset, no history
  aa.begin_step();
  aa.absorb(0, 4, z.data(), tz.data(), partial.data());
  aa.commit(partial.data());
  EXPECT_EQ(aa.columns(), 0);
  EXPECT_THROW(aa.reset(5), std::invalid_argument);
}

}  // namespace
}  // namespace turboadmm::detail
