#pragma once
// The inverse of a small symmetric positive definite matrix (internal): the agent QPs' condensed
// Hessian (mT × mT, ~40 × 40), inverted at setup and whenever a change is too large for a
// Woodbury update. Cholesky H = L Lᵀ, then M = L⁻¹ column by column (zeros above the diagonal
// skipped), then H⁻¹ = Mᵀ M by the vector kernels' products. Eigen's llt().solve(I) does n³/6
// more and, at this size, spends most of its time outside the arithmetic (blocking and packing
// for large matrices).

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

// Hinv = H⁻¹, reading H's lower triangle only; `work` is scratch (n × 2n, allocated only for a
// new size). False when a Cholesky pivot is not positive (H not numerically positive definite);
// Hinv is then unspecified.
template <class SymmetricMatrix>
bool spd_inverse(const SymmetricMatrix& H, Matrix& Hinv, Matrix& work);

}  // namespace turboadmm::detail
