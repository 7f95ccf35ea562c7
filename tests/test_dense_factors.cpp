// The agent QPs' small dense factors (internal): the working set's updatable Cholesky factor
// (src/backends/admm/updatable_cholesky.hpp) — after any sequence of appends and removals its
// L Lᵀ equals the Gram matrix of the rows it holds, it solves with that matrix, and it refuses
// a row that depends on the others — and the condensed Hessian's inverse
// (src/common/spd_inverse.hpp) against H·H⁻¹ = I, for both storage orders, and its refusal of
// an indefinite matrix.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <cmath>
#include <algorithm>
#include <random>
#include <vector>

#include "backends/admm/updatable_cholesky.hpp"
#include "common/spd_inverse.hpp"

namespace turboadmm::detail {
namespace {

constexpr double kPivot = 1e-9;

// Gram entries of rows of a random matrix E (n × dim): S = E Eᵀ.
struct Rows {
  Matrix E;
  double gram(int a, int b) const { return E.row(a).dot(E.row(b)); }
};

Rows random_rows(int n, int dim, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Rows r{Matrix(n, dim)};
  for (Eigen::Index k = 0; k < r.E.size(); ++k) r.E.data()[k] = normal(rng);
  return r;
}

bool append(UpdatableCholesky& f, const Rows& rows, const std::vector<int>& held, int id) {
  std::vector<double> s(held.size() + 1);
  for (size_t k = 0; k < held.size(); ++k) s[k] = rows.gram(held[k], id);
  s[held.size()] = rows.gram(id, id);
  return f.append(s.data(), kPivot);
}

void expect_factors(const UpdatableCholesky& f, const Rows& rows, const std::vector<int>& held) {
  const int n = static_cast<int>(held.size());
  ASSERT_EQ(f.size(), n);
  Matrix S(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) S(i, j) = rows.gram(held[i], held[j]);
  Matrix L;
  f.copy_lower(L);
  EXPECT_LE((L * L.transpose() - S).cwiseAbs().maxCoeff(), 1e-11 * (1.0 + S.cwiseAbs().maxCoeff()));
  for (int i = 0; i < n; ++i) EXPECT_GT(L(i, i), 0.0);
  const Vector b = Vector::LinSpaced(n, -1.0, 2.0);
  Vector x = b;
  f.solve_in_place(x.data());
  EXPECT_LE((S * x - b).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + b.cwiseAbs().maxCoeff()));
}

TEST(UpdatableCholesky, EqualsTheGramMatrixAfterAppendsAndRemovals) {
  const Rows rows = random_rows(30, 40, 7);
  UpdatableCholesky f;
  f.reserve(40);
  std::vector<int> held;
  std::mt19937 rng(3);
  for (int round = 0; round < 200; ++round) {
    const bool add = held.size() < 3 || (held.size() < 30 && rng() % 3 != 0);
    if (add) {
      std::vector<int> out;
      for (int id = 0; id < 30; ++id)
        if (std::find(held.begin(), held.end(), id) == held.end()) out.push_back(id);
      const int id = out[rng() % out.size()];
      ASSERT_TRUE(append(f, rows, held, id)) << "independent rows (30 of rank 40) must be accepted";
      held.push_back(id);
    } else {
      const int k = static_cast<int>(rng() % held.size());  // first, middle and last rows alike
      f.remove(k);
      held.erase(held.begin() + k);
    }
    expect_factors(f, rows, held);
  }
}

TEST(UpdatableCholesky, RefusesADependentRowAndStaysUnchanged) {
  Rows rows = random_rows(6, 8, 11);
  rows.E.row(5) = 2.0 * rows.E.row(0) - rows.E.row(3);  // in the span of rows 0 and 3
  UpdatableCholesky f;
  f.reserve(8);
  std::vector<int> held;
  for (int id : {0, 1, 3}) {
    ASSERT_TRUE(append(f, rows, held, id));
    held.push_back(id);
  }
  EXPECT_FALSE(append(f, rows, held, 5));
  expect_factors(f, rows, held);
  f.remove(0);  // without row 0, row 5 is independent of {1, 3}
  held.erase(held.begin());
  EXPECT_TRUE(append(f, rows, held, 5));
  held.push_back(5);
  expect_factors(f, rows, held);
}

TEST(UpdatableCholesky, RefusesRowsBeyondItsCapacityAndRankOfTheSpace) {
  const Rows rows = random_rows(5, 3, 5);  // 5 rows in R³: at most 3 independent
  UpdatableCholesky f;
  f.reserve(4);
  std::vector<int> held;
  for (int id = 0; id < 5; ++id)
    if (append(f, rows, held, id)) held.push_back(id);
  EXPECT_EQ(held.size(), 3u);
  expect_factors(f, rows, held);
}

// A random SPD matrix with condition number ~1e6 (eigenvalues 1e-3 .. 1e3).
Matrix random_spd(int n, unsigned seed) {
  const Rows q = random_rows(n, n, seed);
  const Eigen::HouseholderQR<Matrix> qr(q.E);
  const Matrix Q = qr.householderQ();
  Vector eig(n);
  for (int i = 0; i < n; ++i) eig[i] = std::pow(10.0, -3.0 + 6.0 * i / (n - 1));
  return Q * eig.asDiagonal() * Q.transpose();
}

TEST(SpdInverse, InvertsSymmetricPositiveDefiniteMatricesInBothStorageOrders) {
  for (int n : {1, 2, 7, 40, 61}) {
    const Matrix H = n == 1 ? Matrix::Constant(1, 1, 2.5) : random_spd(n, 20 + n);
    Matrix Hinv, work;
    ASSERT_TRUE(spd_inverse(H, Hinv, work)) << n;
    EXPECT_LE((H * Hinv - Matrix::Identity(n, n)).cwiseAbs().maxCoeff(), 1e-8) << n;  // cond ~1e6
    EXPECT_LE((Hinv - Hinv.transpose()).cwiseAbs().maxCoeff(), 0.0) << n;              // exactly symmetric
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Hr = H;
    Matrix Hinv_r;
    ASSERT_TRUE(spd_inverse(Hr, Hinv_r, work)) << n;
    EXPECT_EQ((Hinv_r - Hinv).cwiseAbs().maxCoeff(), 0.0) << n;  // reads the same entries
  }
}

TEST(SpdInverse, RefusesAMatrixThatIsNotPositiveDefinite) {
  Matrix H = random_spd(6, 3);
  Matrix Hinv, work;
  H(4, 4) = -1.0;  // a negative diagonal: no Cholesky factor
  EXPECT_FALSE(spd_inverse(H, Hinv, work));
  const Matrix singular = Matrix::Ones(5, 5);  // rank one
  EXPECT_FALSE(spd_inverse(singular, Hinv, work));
}

}  // namespace
}  // namespace turboadmm::detail
