#include "common/spd_inverse.hpp"

#include <cmath>

namespace turboadmm::detail {

namespace {

// L (lower, in place of the lower triangle of L) with L Lᵀ = the matrix held there:
// right-looking, each update an axpy down a column.
bool cholesky_in_place(Matrix& L) {
  const Eigen::Index n = L.rows();
  for (Eigen::Index k = 0; k < n; ++k) {
    double* lk = L.col(k).data();
    if (!(lk[k] > 0.0)) return false;
    const double d = std::sqrt(lk[k]);
    lk[k] = d;
    for (Eigen::Index i = k + 1; i < n; ++i) lk[i] /= d;
    for (Eigen::Index j = k + 1; j < n; ++j) {
      double* lj = L.col(j).data();
      const double ljk = lk[j];
      for (Eigen::Index i = j; i < n; ++i) lj[i] -= lk[i] * ljk;
    }
  }
  return true;
}

}  // namespace

template <class SymmetricMatrix>
bool spd_inverse(const SymmetricMatrix& H, Matrix& Hinv, Matrix& work) {
  const Eigen::Index n = H.rows();
  work.resize(n, n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = j; i < n; ++i) work(i, j) = H(i, j);
  if (!cholesky_in_place(work)) return false;
  // M = L⁻¹ into Hinv's lower triangle: column j solves L m = e_j from row j on.
  Hinv.resize(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    double* m = Hinv.col(j).data();
    for (Eigen::Index i = 0; i < n; ++i) m[i] = i == j ? 1.0 : 0.0;
    for (Eigen::Index k = j; k < n; ++k) {
      const double* lk = work.col(k).data();
      m[k] /= lk[k];
      const double mk = m[k];
      for (Eigen::Index i = k + 1; i < n; ++i) m[i] -= mk * lk[i];
    }
  }
  // H⁻¹ = Mᵀ M: entry (i, j), i ≤ j, is the dot of columns i and j of M from row j on. M goes
  // to `work` first (Hinv is overwritten).
  work = Hinv;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double* mj = work.col(j).data();
    for (Eigen::Index i = 0; i <= j; ++i) {
      const double* mi = work.col(i).data();
      double s = 0.0;
      for (Eigen::Index k = j; k < n; ++k) s += mi[k] * mj[k];
      Hinv(i, j) = s;
      Hinv(j, i) = s;
    }
  }
  return true;
}

template bool spd_inverse<Matrix>(const Matrix&, Matrix&, Matrix&);
template bool spd_inverse<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>&, Matrix&, Matrix&);

}  // namespace turboadmm::detail
