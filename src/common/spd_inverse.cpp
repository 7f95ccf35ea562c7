#include "common/spd_inverse.hpp"

#include "common/vector_kernels.hpp"

namespace turboadmm::detail {

template <class SymmetricMatrix>
bool spd_inverse(const SymmetricMatrix& H, Matrix& Hinv, Matrix& work) {
  const Eigen::Index n = H.rows();
  work.resize(n, 2 * n);  // [L, then Mᵀ | Mᵀ M]
  double* L = work.data();
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = j; i < n; ++i) L[j * n + i] = H(i, j);
  // M = L⁻¹ into Hinv (zero above the diagonal), L's work in place: the vector set's kernel.
  Hinv.resize(n, n);
  if (!kernels::active().inverse_cholesky_factor(n, L, Hinv.data())) return false;
  // H⁻¹ = Mᵀ M by the vector kernels (one matvec of Mᵀ per column of M: the column dots of a
  // triangular form do not vectorize), then its two triangles averaged (exactly symmetric).
  auto Mt = work.leftCols(n);
  auto product = work.rightCols(n);
  Mt = Hinv.transpose();
  kernels::multiply(n, n, n, Mt.data(), n, Hinv.data(), n, product.data(), n, false);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = j; i < n; ++i) Hinv(i, j) = Hinv(j, i) = 0.5 * (product(i, j) + product(j, i));
  return true;
}

template bool spd_inverse<Matrix>(const Matrix&, Matrix&, Matrix&);
template bool spd_inverse<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>&, Matrix&, Matrix&);

}  // namespace turboadmm::detail
