// The portable kernel set and the choice between it and the AVX2 one (vector_kernels.hpp).
#include "common/vector_kernels.hpp"

#include <cstdlib>
#include <cstring>

#include <Eigen/Core>

#include "common/vector_kernels_impl.hpp"

namespace turboadmm::detail::kernels {

#if defined(TURBOADMM_AVX2_KERNELS)
const Kernels& avx2_kernels();  // vector_kernels_avx2.cpp
#endif

namespace {

#if defined(__AVX__)
constexpr int kPortableWidth = 4;  // the whole build targets AVX already
#else
constexpr int kPortableWidth = 2;
#endif

// Eigen's product: on two-double lanes as fast as a sweep of our own (and its results are the
// ones the portable build always had).
void eigen_matvec(long rows, long cols, const double* A, long lda, const double* x, double* y, bool accumulate) {
  using Stride = Eigen::OuterStride<>;
  const Eigen::Map<const Eigen::MatrixXd, 0, Stride> a(A, rows, cols, Stride(lda));
  const Eigen::Map<const Eigen::VectorXd> v(x, cols);
  Eigen::Map<Eigen::VectorXd> out(y, rows);
  if (accumulate)
    out.noalias() += a * v;
  else
    out.noalias() = a * v;
}

bool processor_has_avx2() {
#if defined(TURBOADMM_AVX2_KERNELS) && (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

}  // namespace

const Kernels& portable() {
  static const Kernels k{"portable", &eigen_matvec, &absorb<kPortableWidth>, &propose<kPortableWidth>, nullptr,
                              &pair_step_2d<2>, &within<kPortableWidth>, &inverse_cholesky_factor};
  return k;
}

const Kernels* avx2() {
#if defined(TURBOADMM_AVX2_KERNELS)
  static const bool supported = processor_has_avx2();
  return supported ? &avx2_kernels() : nullptr;
#else
  return nullptr;
#endif
}

const Kernels& active() {
  static const Kernels* const chosen = [] {
    const char* forced = std::getenv("TURBOADMM_KERNELS");
    if (forced != nullptr && std::strcmp(forced, "portable") == 0) return &portable();
    return avx2() != nullptr ? avx2() : &portable();
  }();
  return *chosen;
}

}  // namespace turboadmm::detail::kernels
