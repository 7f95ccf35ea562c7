// The polish's pair-row dual (src/nonconvex_admm/polish.hpp, internal): λ = argmin ½λᵀKλ − bᵀλ over
// 0 ≤ λ ≤ μ, solved by primal-dual active-set steps whose free-row systems go through one factor
// of the whole K (a Schur complement on the bound rows) and a factor of an earlier K refined
// against the new one. Checked against the problem's KKT conditions and against the objective an
// independent method (accelerated projected gradient) reaches, on singular K (more rows than the
// agents' free directions, as in crowds), with many rows at a bound, and warm-started on a
// perturbed K.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "nonconvex_admm/polish.hpp"

namespace turboadmm::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct BoxQp {
  Matrix K;
  Vector b;
  double mu;
  double objective(const Vector& l) const { return 0.5 * l.dot(K * l) - b.dot(l); }
};

// The dual of min ½‖x‖² s.t. E_r x ≥ d_r (x ∈ R^rank, one row r per pair row): K = E Eᵀ, singular
// when rank < rows, and b = d, here d = E z − s for a random z with slack s ≥ 0: the rows are
// feasible (the dual is bounded), and the `slack_share` of them with a large slack do not act
// (λ = 0).
BoxQp random_qp(int rows, int rank, double slack_share, double mu, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Matrix E(rows, rank);
  for (Eigen::Index k = 0; k < E.size(); ++k) E.data()[k] = normal(rng);
  Vector z(rank);
  for (Eigen::Index k = 0; k < rank; ++k) z[k] = 3.0 * normal(rng);
  BoxQp q{E * E.transpose(), E * z, mu};
  for (int r = 0; r < rows; ++r) q.b[r] -= uniform(rng) < slack_share ? 10.0 * (1.0 + uniform(rng)) : 0.1 * uniform(rng);
  return q;
}

// The KKT conditions of the box QP at λ, gradient g = Kλ − b: λ within [0, μ], g = 0 on the free
// rows, g ≥ 0 at λ = 0 and g ≤ 0 at λ = μ, all to `tol`.
void expect_kkt(const BoxQp& q, const Vector& l, double tol) {
  const Vector g = q.K * l - q.b;
  const double at = 1e-9 * (1.0 + l.cwiseAbs().maxCoeff());
  for (Eigen::Index r = 0; r < l.size(); ++r) {
    ASSERT_GE(l[r], -at) << "row " << r;
    ASSERT_LE(l[r], q.mu + at) << "row " << r;
    if (l[r] <= at) EXPECT_GE(g[r], -tol) << "row " << r << " at 0";
    else if (l[r] >= q.mu - at) EXPECT_LE(g[r], tol) << "row " << r << " at mu";
    else EXPECT_NEAR(g[r], 0.0, tol) << "row " << r << " free";
  }
}

// Accelerated projected gradient (FISTA with restarts): a different method to the same optimum.
double projected_gradient_objective(const BoxQp& q, int iterations) {
  const double L = Eigen::SelfAdjointEigenSolver<Matrix>(q.K, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
  Vector l = Vector::Zero(q.b.size()), y = l, previous = l;
  double t = 1.0, f_last = q.objective(l);
  for (int k = 0; k < iterations; ++k) {
    l = (y - (q.K * y - q.b) / L).cwiseMax(0.0).cwiseMin(q.mu);
    const double f = q.objective(l);
    if (f > f_last) t = 1.0;  // restart
    const double t_next = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * t * t));
    y = l + ((t - 1.0) / t_next) * (l - previous);
    previous = l, t = t_next, f_last = f;
  }
  return q.objective(l);
}

void expect_solved(const BoxQp& q, PolishWarmStart& warm) {
  Vector l;
  ASSERT_TRUE(rows_dual(q.K, q.b, q.mu, l, warm));
  const double scale = 1.0 + q.b.cwiseAbs().maxCoeff();
  expect_kkt(q, l, 1e-6 * scale);
  const double reference = projected_gradient_objective(q, 20000);
  EXPECT_LE(q.objective(l), reference + 1e-7 * std::abs(reference)) << "projected gradient found a lower objective";
}

TEST(PolishDual, SolvesBoxQpsWithSingularMatricesAndManyBoundRows) {
  for (unsigned seed = 0; seed < 4; ++seed)
    for (const double slack : {0.1, 0.5})
      for (const int rank : {80, 70}) {  // 80 rows: K singular at 70
        SCOPED_TRACE("seed " + std::to_string(seed) + " rank " + std::to_string(rank) + " slack " +
                     std::to_string(slack));
        BoxQp q = random_qp(80, rank, slack, kInf, seed);
        PolishWarmStart cold;
        expect_solved(q, cold);
        // An upper bound that holds some rows: the largest multiplier's half.
        Vector l;
        PolishWarmStart probe;
        ASSERT_TRUE(rows_dual(q.K, q.b, kInf, l, probe));
        q.mu = 0.5 * l.maxCoeff();
        PolishWarmStart capped;
        expect_solved(q, capped);
      }
}

// The second solve starts from the first's dual state and factor, of a slightly different K (the
// next re-linearization's): the stale factor is refined against the new K, or refactored.
TEST(PolishDual, AWarmStartOnAPerturbedMatrixReachesTheNewOptimum) {
  for (unsigned seed = 0; seed < 4; ++seed)
    for (const double perturbation : {1e-6, 1e-3, 1e-1}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + " perturbation " + std::to_string(perturbation));
      const BoxQp q = random_qp(80, 80, 0.3, kInf, seed);
      PolishWarmStart warm;
      Vector l;
      ASSERT_TRUE(rows_dual(q.K, q.b, q.mu, l, warm));
      ASSERT_EQ(warm.factor.size, 80);
      BoxQp next = q;
      const BoxQp delta = random_qp(80, 80, 0.0, kInf, seed + 100);
      next.K += perturbation * delta.K;
      expect_solved(next, warm);
    }
}

}  // namespace
}  // namespace turboadmm::detail
