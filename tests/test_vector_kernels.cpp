// The vector kernels (src/common/vector_kernels.hpp, internal), both sets: the portable one and,
// where this processor has AVX2 and FMA, the AVX2 one. Each is checked against plain scalar
// loops on sizes that leave every lane and block remainder (rows and lengths 0..45), with and
// without accumulation, for every column count the sweeps take at compile time.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "common/vector_kernels.hpp"

namespace turboadmm::detail::kernels {
namespace {

std::vector<const Kernels*> sets() {
  std::vector<const Kernels*> s{&portable()};
  if (avx2() != nullptr) s.push_back(avx2());
  return s;
}

std::vector<double> random_vector(std::mt19937_64& rng, long n) {
  std::normal_distribution<double> normal;
  std::vector<double> v(static_cast<size_t>(n));
  for (double& x : v) x = normal(rng);
  return v;
}

double close(double a, double b) { return std::abs(a - b) <= 1e-12 * (1.0 + std::abs(b)); }

TEST(VectorKernels, TheActiveSetIsOneOfThem) {
  const Kernels& a = active();
  EXPECT_TRUE(&a == &portable() || &a == avx2());
  if (avx2() != nullptr) {
    EXPECT_STREQ(avx2()->name, "avx2");
  }
  EXPECT_STREQ(portable().name, "portable");
}

TEST(VectorKernels, MatvecEqualsTheScalarProduct) {
  std::mt19937_64 rng(5);
  for (const Kernels* k : sets()) {
    SCOPED_TRACE(k->name);
    for (long rows : {0L, 1L, 3L, 4L, 7L, 19L, 20L, 21L, 40L, 45L})
      for (long cols : {0L, 1L, 5L, 40L, 41L})
        for (bool accumulate : {false, true}) {
          const long lda = rows + 3;  // a block of a taller matrix
          const std::vector<double> A = random_vector(rng, lda * cols + 1), x = random_vector(rng, cols);
          std::vector<double> y = random_vector(rng, rows), expected = y;
          for (long i = 0; i < rows; ++i) {
            double v = accumulate ? expected[i] : 0.0;
            for (long j = 0; j < cols; ++j) v += A[j * lda + i] * x[j];
            expected[i] = v;
          }
          k->matvec(rows, cols, A.data(), lda, x.data(), y.data(), accumulate);
          for (long i = 0; i < rows; ++i)
            ASSERT_TRUE(close(y[i], expected[i])) << rows << "x" << cols << " row " << i;
        }
  }
}

TEST(VectorKernels, AbsorbAndProposeEqualTheScalarSweeps) {
  std::mt19937_64 rng(9);
  for (const Kernels* k : sets()) {
    SCOPED_TRACE(k->name);
    for (long n : {0L, 1L, 2L, 3L, 5L, 8L, 33L, 45L})
      for (int columns = 0; columns <= kSweptColumns; ++columns)
        for (bool new_column : {false, true}) {
          const std::vector<double> z = random_vector(rng, n), tz = random_vector(rng, n);
          std::vector<double> g = random_vector(rng, n), tz_prev = random_vector(rng, n);
          std::vector<double> dg(static_cast<size_t>(n)), df(static_cast<size_t>(n));
          std::vector<std::vector<double>> cols;
          for (int j = 0; j < columns; ++j) cols.push_back(random_vector(rng, n));
          if (new_column && columns > 0) cols[0] = dg;  // the new column among those dotted
          // Scalar reference first (on copies).
          const std::vector<double> tz_prev_old = tz_prev;
          std::vector<double> g_ref = g, tzp_ref = tz_prev, dg_ref(static_cast<size_t>(n));
          double gg = 0.0, dgg = 0.0;
          std::vector<double> dots(static_cast<size_t>(columns), 0.0);
          for (long i = 0; i < n; ++i) {
            const double g_new = tz[i] - z[i];
            if (new_column) {
              dg_ref[i] = g_new - g_ref[i];
              dgg += dg_ref[i] * g_ref[i];
            }
            gg += g_new * g_new;
            g_ref[i] = g_new;
            tzp_ref[i] = tz[i];
          }
          if (new_column)
            for (int j = 0; j < columns; ++j)
              for (long i = 0; i < n; ++i) dots[j] += dg_ref[i] * (j == 0 ? dg_ref[i] : cols[j][i]);
          AbsorbStreams s{n, z.data(), tz.data(), g.data(), tz_prev.data(), nullptr, nullptr, {}};
          if (new_column) {
            s.dg = columns > 0 ? cols[0].data() : dg.data();
            s.df = df.data();
          }
          for (int j = 0; j < columns; ++j) s.cols[j] = cols[j].data();
          double sums[kSweptColumns + 2] = {};
          k->absorb(s, new_column ? columns : 0, sums);
          ASSERT_TRUE(close(sums[0], gg));
          for (long i = 0; i < n; ++i) {
            ASSERT_EQ(g[i], g_ref[i]);
            ASSERT_EQ(tz_prev[i], tzp_ref[i]);
            if (!new_column) continue;
            ASSERT_EQ(s.dg[i], dg_ref[i]);
            ASSERT_EQ(df[i], tz[i] - tz_prev_old[i]);
          }
          if (new_column) {
            for (int j = 0; j < columns; ++j) ASSERT_TRUE(close(sums[1 + j], dots[j])) << "column " << j;
            ASSERT_TRUE(close(sums[1 + columns], dgg));
          }
          // propose: out = tz − Σ γ_j col_j, in place too.
          const std::vector<double> gamma = random_vector(rng, columns);
          std::vector<const double*> ptrs;
          for (const auto& c : cols) ptrs.push_back(c.data());
          std::vector<double> out(static_cast<size_t>(n)), in_place = tz;
          k->propose(n, columns, ptrs.data(), gamma.data(), tz.data(), out.data());
          k->propose(n, columns, ptrs.data(), gamma.data(), in_place.data(), in_place.data());
          for (long i = 0; i < n; ++i) {
            double v = tz[i];
            for (int j = 0; j < columns; ++j) v -= gamma[j] * cols[j][i];
            ASSERT_TRUE(close(out[i], v));
            ASSERT_EQ(in_place[i], out[i]);
          }
        }
  }
}

// The AVX2 set's rollout against the scalar recursion: every state to 1e-12, and with the box
// check, false exactly when some state leaves [lo, hi].
TEST(VectorKernels, RollOutEqualsTheScalarRecursionAndItsCheckTheBoxes) {
  std::mt19937_64 rng(9);
  for (const Kernels* k : sets()) {
    SCOPED_TRACE(k->name);
    if (k->roll_out_4x2 == nullptr) continue;  // the portable set: the maps' own rollout
    for (int trial = 0; trial < 50; ++trial) {
      const int T = 1 + trial % 23;
      std::vector<double> A = random_vector(rng, 16), B = random_vector(rng, 8), x0 = random_vector(rng, 4),
                          u = random_vector(rng, 2 * T);
      for (double& a : A) a *= 0.5;  // keep the states of order one
      std::vector<double> expected(4 * (T + 1));
      for (int r = 0; r < 4; ++r) expected[r] = x0[r];
      for (int t = 0; t < T; ++t)
        for (int r = 0; r < 4; ++r) {
          double v = 0.0;
          for (int c = 0; c < 4; ++c) v += A[4 * c + r] * expected[4 * t + c];
          for (int c = 0; c < 2; ++c) v += B[4 * c + r] * u[2 * t + c];
          expected[4 * (t + 1) + r] = v;
        }
      // Boxes that the trajectory leaves at some step on odd trials, never on even ones.
      const double wide = 1e9, narrow = trial % 2 == 1 ? 0.5 : wide;
      const std::vector<double> lo(4, -narrow), hi(4, narrow);
      int first_outside = T + 1;
      for (int t = 1; t <= T && first_outside > T; ++t)
        for (int r = 0; r < 4; ++r)
          if (std::abs(expected[4 * t + r]) > narrow) first_outside = t;
      std::vector<double> x(4 * (T + 1), 0.0);
      const bool inside = k->roll_out_4x2(T, A.data(), B.data(), x0.data(), lo.data(), hi.data(), u.data(), x.data(), true);
      EXPECT_EQ(inside, first_outside > T) << "trial " << trial;
      for (int i = 0; i < 4 * (T + 1); ++i) ASSERT_TRUE(close(x[i], expected[i])) << "trial " << trial << " entry " << i;
      // Unchecked: every state, whatever the boxes.
      k->roll_out_4x2(T, A.data(), B.data(), x0.data(), lo.data(), hi.data(), u.data(), x.data(), false);
      for (int i = 0; i < 4 * (T + 1); ++i) ASSERT_TRUE(close(x[i], expected[i])) << "trial " << trial << " entry " << i;
    }
  }
}

// within: true exactly when every entry lies in its box (ends included), for every length's
// lane remainder, one entry out (below, above, NaN) at every position.
TEST(VectorKernels, WithinIsTheScalarBoxTest) {
  std::mt19937_64 rng(11);
  for (const Kernels* k : sets()) {
    SCOPED_TRACE(k->name);
    for (long n = 0; n <= 13; ++n) {
      std::vector<double> lo = random_vector(rng, n), v(static_cast<size_t>(n)), hi(static_cast<size_t>(n));
      for (long i = 0; i < n; ++i) {
        hi[i] = lo[i] + 1.0;
        v[i] = i % 3 == 0 ? lo[i] : (i % 3 == 1 ? hi[i] : lo[i] + 0.5);  // the ends count as inside
      }
      EXPECT_TRUE(k->within(n, v.data(), lo.data(), hi.data())) << n;
      for (long bad = 0; bad < n; ++bad)
        for (const double out : {-1e-12, 1.0 + 1e-12, std::nan("")}) {
          std::vector<double> w = v;
          w[bad] = std::isnan(out) ? out : lo[bad] + out;
          EXPECT_FALSE(k->within(n, w.data(), lo.data(), hi.data())) << n << " " << bad << " " << out;
        }
    }
  }
}

// inverse_cholesky_factor: L Lᵀ reproduces the matrix, L M = I (M lower triangular), for sizes
// around the lane widths; a matrix that is not positive definite is refused.
TEST(VectorKernels, InverseCholeskyFactorIsTheFactorsInverse) {
  std::mt19937_64 rng(13);
  for (const Kernels* k : sets()) {
    SCOPED_TRACE(k->name);
    for (long n : {1L, 2L, 3L, 5L, 8L, 13L, 40L}) {
      const std::vector<double> r = random_vector(rng, n * n);
      std::vector<double> A(static_cast<size_t>(n * n), 0.0);  // A = R Rᵀ + n I
      for (long i = 0; i < n; ++i)
        for (long j = 0; j < n; ++j) {
          double v = i == j ? static_cast<double>(n) : 0.0;
          for (long c = 0; c < n; ++c) v += r[i + c * n] * r[j + c * n];
          A[i + j * n] = v;
        }
      std::vector<double> L = A, M(static_cast<size_t>(n * n), -1.0);
      ASSERT_TRUE(k->inverse_cholesky_factor(n, L.data(), M.data())) << n;
      for (long i = 0; i < n; ++i)
        for (long j = 0; j <= i; ++j) {
          double llt = 0.0, lm = 0.0;
          for (long c = 0; c <= j; ++c) llt += L[i + c * n] * L[j + c * n];
          for (long c = j; c <= i; ++c) lm += L[i + c * n] * M[c + j * n];
          EXPECT_NEAR(llt, A[i + j * n], 1e-12 * n * n) << n << " (" << i << ", " << j << ")";
          EXPECT_NEAR(lm, i == j ? 1.0 : 0.0, 1e-12 * n) << n << " (" << i << ", " << j << ")";
          if (j < i) {
            EXPECT_EQ(M[j + i * n], 0.0);  // above the diagonal
          }
        }
      std::vector<double> indefinite = A;
      indefinite[(n - 1) + (n - 1) * n] = -1.0;  // a negative last pivot
      std::vector<double> M2(static_cast<size_t>(n * n));
      EXPECT_FALSE(k->inverse_cholesky_factor(n, indefinite.data(), M2.data())) << n;
    }
  }
}

}  // namespace
}  // namespace turboadmm::detail::kernels
