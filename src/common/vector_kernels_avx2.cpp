// The AVX2 + FMA kernel set (vector_kernels.hpp): this file alone is compiled with -mavx2 -mfma.
#include "common/vector_kernels_impl.hpp"

namespace turboadmm::detail::kernels {

const Kernels& avx2_kernels() {
  static const Kernels k{"avx2", &matvec<4>, &absorb<4>, &propose<4>, &roll_out_4x2, &pair_step_2d<4>, &within<4>,
                          &inverse_cholesky_factor};
  return k;
}

}  // namespace turboadmm::detail::kernels
