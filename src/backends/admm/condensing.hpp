#pragma once
// The condensed form of an agent's dynamics (internal): the states x_1..x_T stacked are
// φ + Γ u, u = [u_0; …; u_{T−1}]. Shared by the agent QP's condensed form (row-major Γ, for
// qpOASES) and the active-set polish; with the tracking cost's linear terms (the ADMM engine and
// the MPC warm start's tail re-plan).

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

// The tracking cost's linear terms h_t = −H_t r_t (H_t = Q, the last Q_T), t = 1..T as columns
// 0..T−1: ½(x − r)ᵀH(x − r) up to a constant. Into `track`, resized only if its shape differs
// (a control step's update reuses it).
inline void tracking_term(const AgentModel& a, int T, Matrix& track) {
  track.resize(a.state_dim(), T);
  for (int t = 1; t <= T; ++t) track.col(t - 1).noalias() = -(t == T ? a.Q_T : a.Q) * a.reference.col(t);
}

// φ = [A x0; A² x0; …; A^T x0]: the states with every input zero.
inline void free_response(const AgentModel& a, int horizon, Vector& phi) {
  const int n = a.state_dim();
  phi.resize(static_cast<Eigen::Index>(horizon) * n);  // a no-op at a control step: no allocation
  if (horizon == 0) return;
  phi.head(n).noalias() = a.A * a.x0;
  for (int k = 1; k < horizon; ++k) phi.segment(k * n, n).noalias() = a.A * phi.segment((k - 1) * n, n);
}

// Γ (nT × mT, block lower triangular: block (t, s) = A^{t−s} B for x_{t+1} ← u_s) and φ.
template <class GammaMatrix>
void condense_dynamics(const AgentModel& a, int horizon, GammaMatrix& Gamma, Vector& phi) {
  const int T = horizon, n = a.state_dim(), m = a.input_dim();
  // x_t = A^t x0 + Σ_{s<t} A^{t−1−s} B u_s.
  Gamma.setZero(T * n, T * m);
  free_response(a, T, phi);
  Matrix Ak_B = a.B;  // A^k B
  for (int k = 0; k < T; ++k) {
    for (int s = 0; s + k < T; ++s) Gamma.block((s + k) * n, s * m, n, m) = Ak_B;  // x_{s+k+1} ← u_s
    Ak_B = a.A * Ak_B;
  }
}

}  // namespace turboadmm::detail
