#pragma once
// Affine LQR by Riccati recursion (docs/design.md §4.4), one agent:
//
//   minimize   Σ_{t=0}^{T−1} ½ u_tᵀ R u_t  +  Σ_{t=1}^{T} ½ x_tᵀ H_t x_t + h_tᵀ x_t
//   subject to x_{t+1} = A x_t + B u_t,  x_0 given          (no boxes)
//
// The gains depend only on A, B, R and the H_t, so they are computed once (per ADMM
// penalty ρ) and never change: one object may serve several threads. Each solve() is a backward pass for the affine terms and a forward rollout,
// O(T n²), with no allocation once the solution has its shape.
//
// Costates: λ_t = P_t x_t + p_t (t = 1..T) is the multiplier of the dynamics row
//   x_t − A x_{t−1} − B u_{t−1} = 0   in the Lagrangian  f − Σ_t λ_tᵀ(x_t − A x_{t−1} − B u_{t−1}),
// i.e. stationarity reads H_t x_t + h_t − λ_t + Aᵀ λ_{t+1} = 0 (λ_{T+1} = 0). This is the sign
// qpOASES uses for the multipliers y of equality rows written as `lbA ≤ E z ≤ ubA`.

#include <vector>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm {

struct RiccatiSolution {
  Matrix states;    // n × (T+1), column 0 is x_0
  Matrix inputs;    // m × T
  Matrix costates;  // n × T, column t−1 is λ_t
  Matrix affine;    // n × (T+1), column t is p_t (column 0 unused): workspace of solve()
};

class RiccatiRecursion {
 public:
  // state_hessians[t−1] is H_t, t = 1..T (symmetric PSD, n × n); R symmetric PD.
  // Throws InvalidInputError on mismatched shapes or when R + BᵀP_{t+1}B is not PD.
  RiccatiRecursion(const Matrix& A, const Matrix& B, const Matrix& R, std::vector<Matrix> state_hessians);

  int horizon() const { return static_cast<int>(P_.size()); }
  int state_dim() const { return static_cast<int>(A_.rows()); }
  int input_dim() const { return static_cast<int>(B_.cols()); }

  // h is n × T (column t−1 is h_t). Writes into `out`, resizing it only if its shape differs.
  void solve(const Vector& x0, const Matrix& h, RiccatiSolution& out) const;
  RiccatiSolution solve(const Vector& x0, const Matrix& h) const;

  // The pieces of solve() for a caller's own rollout (e.g. clipped inputs, or from a later
  // stage): the affine terms p_t for t = first..T into columns of `affine` (n × (T+1), resized
  // if its shape differs; first ≥ 1), and the policy's input u_t = K_t x + M_t p_{t+1} at stage t.
  void backward(const Matrix& h, Matrix& affine, int first = 1) const;
  void policy(int t, const Vector& x, const Matrix& affine, Vector& u) const;

  const Matrix& feedback_gain(int t) const { return K_[t]; }  // K_t, t = 0..T−1
  const Matrix& cost_to_go(int t) const { return P_[t - 1]; }  // P_t, t = 1..T

 private:
  Matrix A_, B_;
  std::vector<Matrix> K_;        // K_t = −Quu⁻¹ BᵀP_{t+1}A
  std::vector<Matrix> M_;        // M_t = −Quu⁻¹ Bᵀ: k_t = M_t p_{t+1}
  std::vector<Matrix> closed_;   // (A + B K_t)ᵀ: p_t = h_t + (A + B K_t)ᵀ p_{t+1}
  std::vector<Matrix> P_;        // P_t, t = 1..T
};

}  // namespace turboadmm
