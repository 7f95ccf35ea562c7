#pragma once
// The few long or dense vector loops that dominate an ADMM iteration, on raw arrays (internal):
// the working-set maps' products (y = A x, A dense and small), the double integrator's rollout,
// the 2-D pair step and Anderson's two sweeps. Built
// twice: portable (the build's own flags; two-double lanes on x86-64) and, on x86-64, with AVX2
// and FMA (four-double lanes) in a translation unit of their own; active() picks the AVX2 set
// at run time where the processor has it. A portable build is then as fast here as a
// -march=native one without giving up machines without AVX2.
//
// Results: each set is deterministic (fixed summation orders, independent of threads); the two
// sets differ in rounding (FMA, lane width), so a run on an AVX2 machine and one without agree
// to rounding, not bit for bit.
//
// TURBOADMM_KERNELS=portable in the environment (read once) forces the portable set, e.g. to
// compare the two on one machine.

#include "turboadmm/backends/admm/step_run.hpp"

namespace turboadmm::detail::kernels {

// Anderson's absorb sweep (anderson.cpp): see AndersonAccelerator::absorb.
constexpr int kSweptColumns = 8;  // difference columns one sweep dots with (more: by the caller)
struct AbsorbStreams {
  long length;
  const double *z, *tz;
  double *g, *tz_prev;                // g_prev in, g out; T z of the last step in, this step's out
  double *dg, *df;                    // the new difference columns (nullptr: no column this step)
  const double* cols[kSweptColumns];  // the difference columns to dot with Δg (the new one among them)
};

// One pair's ADMM step, 2-D positions and the half-space set (consensus.cpp:
// PairConsensus::update), over its runs of consecutive active steps. Arrays are 2 × T
// column-major from step 0; before/after (either may be nullptr) receive each run's state as
// four blocks of 2·count doubles (a, b, y_a, y_b), run after run.
struct PairArrays {
  const double *n, *pi, *pj;
  double *a, *b, *ya, *yb;
  double *before, *after;
  double d, alpha, max_move;
};
// Running maxima over the runs of one pair step (the residual pieces; position and dual only
// when the step is `relative`).
struct PairMaxima {
  double primal = 0.0, change = 0.0, position = 0.0, dual = 0.0, shortfall = 0.0;
};

struct Kernels {
  const char* name;  // "portable" or "avx2"
  // y = A x, or y += A x when `accumulate`; A is rows × cols, column-major, leading dimension lda.
  void (*matvec)(long rows, long cols, const double* A, long lda, const double* x, double* y, bool accumulate);
  // sums[0] = ‖g‖²; with a new column also sums[1 + j] = Δgᵀ ΔG_j (j < columns), sums[1 + columns]
  // = Δgᵀ g_prev. columns ≤ kSweptColumns.
  void (*absorb)(const AbsorbStreams& streams, int columns, double* sums);
  // out = tz − Σ_{j<columns} γ_j cols[j]; out may alias tz. columns ≤ kSweptColumns.
  void (*propose)(long n, int columns, const double* const* cols, const double* gamma, const double* tz, double* out);
  // The 2-D double integrator's rollout (n = 4, m = 2): x_t+1 = A x_t + B u_t from x0 into x
  // (4 × (T + 1), column-major; A 4 × 4 and B 4 × 2 column-major), every state; with `check`,
  // false when some state x_1..x_T is outside [lo, hi]. nullptr in the portable set (the
  // working-set maps have their own, bitwise equal to Eigen's fixed-size product).
  bool (*roll_out_4x2)(int T, const double* A, const double* B, const double* x0, const double* lo,
                       const double* hi, const double* u, double* x, bool check);
  // x̂ = α p + (1 − α) w, w ← the (clipped) projection of x̂ + y onto nᵀ(a − b) ≥ d, y ← y + x̂ − w,
  // on the steps of `runs`, the residual pieces' maxima into `maxima`.
  void (*pair_step_2d)(const PairArrays& pair, const StepRun* runs, int run_count, bool relative, PairMaxima& maxima);
  // Whether lo[i] ≤ v[i] ≤ hi[i] for every i < n (false where any of them is NaN).
  bool (*within)(long n, const double* v, const double* lo, const double* hi);
  // L ← the Cholesky factor of the n × n column-major matrix in L's lower triangle (in place),
  // then M ← L⁻¹ (n × n column-major, zero above the diagonal). False at a pivot ≤ 0 (M unset).
  bool (*inverse_cholesky_factor)(long n, double* L, double* M);
};

const Kernels& active();    // the set in use

// C = A B, or C += A B when `accumulate`: A rows × inner (leading dimension lda), B inner × cols
// (ldb), C rows × cols (ldc), all column-major; one matvec of the active set per column of B.
// For the agent QPs' products of a few dozen rows (H⁻¹G, the Woodbury updates), where Eigen's
// general product (packing, blocking; SSE2 only in a portable build) costs several times more.
inline void multiply(long rows, long inner, long cols, const double* A, long lda, const double* B, long ldb, double* C,
                     long ldc, bool accumulate) {
  const Kernels& k = active();
  for (long j = 0; j < cols; ++j) k.matvec(rows, inner, A, lda, B + j * ldb, C + j * ldc, accumulate);
}
const Kernels& portable();  // always there
const Kernels* avx2();      // nullptr where not built or not supported by this processor

}  // namespace turboadmm::detail::kernels
