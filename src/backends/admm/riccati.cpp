#include "turboadmm/backends/admm/riccati.hpp"

#include <Eigen/Cholesky>
#include <string>

#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

void check_shapes(const Matrix& A, const Matrix& B, const Matrix& R, const std::vector<Matrix>& H) {
  const auto n = A.rows();
  if (A.cols() != n) throw InvalidInputError("riccati.A", "must be square");
  if (B.rows() != n) throw InvalidInputError("riccati.B", "must have as many rows as A");
  if (R.rows() != B.cols() || R.cols() != B.cols()) throw InvalidInputError("riccati.R", "must be m × m");
  if (H.empty()) throw InvalidInputError("riccati.state_hessians", "horizon must be >= 1");
  for (size_t t = 0; t < H.size(); ++t)
    if (H[t].rows() != n || H[t].cols() != n)
      throw InvalidInputError("riccati.state_hessians[" + std::to_string(t) + "]", "must be n × n");
}

}  // namespace

RiccatiRecursion::RiccatiRecursion(const Matrix& A, const Matrix& B, const Matrix& R,
                                   std::vector<Matrix> state_hessians)
    : A_(A), B_(B) {
  check_shapes(A, B, R, state_hessians);
  const int T = static_cast<int>(state_hessians.size());
  K_.resize(T);
  M_.resize(T);
  closed_.resize(T);
  P_ = std::move(state_hessians);  // P_T = H_T; the others are overwritten below
  for (int t = T - 1; t >= 0; --t) {
    const Matrix& P_next = P_[t];  // P_{t+1}
    const Matrix BtP = B_.transpose() * P_next;
    const Matrix Quu = R + BtP * B_;
    const Eigen::LLT<Matrix> llt(Quu);
    if (llt.info() != Eigen::Success)
      throw InvalidInputError("riccati.R", "R + BᵀPB is not positive definite at t = " + std::to_string(t));
    K_[t] = -llt.solve(BtP * A_);
    M_[t] = -llt.solve(B_.transpose());
    closed_[t] = (A_ + B_ * K_[t]).transpose();
    if (t >= 1) {
      // P_t = H_t + AᵀP_{t+1}A + QuxᵀK_t, with Qux = BᵀP_{t+1}A.
      Matrix P_t = P_[t - 1] + A_.transpose() * P_next * A_ + (BtP * A_).transpose() * K_[t];
      P_[t - 1] = 0.5 * (P_t + P_t.transpose());  // keep it exactly symmetric
    }
  }
}

void RiccatiRecursion::solve(const Vector& x0, const Matrix& h, RiccatiSolution& out) const {
  const int T = horizon(), n = state_dim(), m = input_dim();
  if (x0.size() != n) throw InvalidInputError("riccati.x0", "must have n entries");
  backward(h, out.affine);  // checks h first
  out.states.resize(n, T + 1);
  out.inputs.resize(m, T);
  out.costates.resize(n, T);
  // Forward: u_t = K_t x_t + k_t with k_t = M_t p_{t+1}; λ_t = P_t x_t + p_t.
  out.states.col(0) = x0;
  for (int t = 0; t < T; ++t) {
    out.inputs.col(t).noalias() = K_[t] * out.states.col(t);
    out.inputs.col(t).noalias() += M_[t] * out.affine.col(t + 1);
    out.states.col(t + 1).noalias() = A_ * out.states.col(t);
    out.states.col(t + 1).noalias() += B_ * out.inputs.col(t);
    out.costates.col(t) = out.affine.col(t + 1);
    out.costates.col(t).noalias() += P_[t] * out.states.col(t + 1);
  }
}

void RiccatiRecursion::backward(const Matrix& h, Matrix& affine, int first) const {
  const int T = horizon(), n = state_dim();
  if (h.rows() != n || h.cols() != T) throw InvalidInputError("riccati.h", "must be n × T");
  if (first < 1 || first > T) throw InvalidInputError("riccati.first", "must be in [1, T]");
  affine.resize(n, T + 1);
  // p_T = h_T, p_t = h_t + (A + B K_t)ᵀ p_{t+1}.
  affine.col(T) = h.col(T - 1);
  for (int t = T - 1; t >= first; --t) {
    affine.col(t) = h.col(t - 1);
    affine.col(t).noalias() += closed_[t] * affine.col(t + 1);
  }
}

void RiccatiRecursion::policy(int t, const Vector& x, const Matrix& affine, Vector& u) const {
  u.noalias() = K_[t] * x;
  u.noalias() += M_[t] * affine.col(t + 1);
}

RiccatiSolution RiccatiRecursion::solve(const Vector& x0, const Matrix& h) const {
  RiccatiSolution out;
  solve(x0, h, out);
  return out;
}

}  // namespace turboadmm
