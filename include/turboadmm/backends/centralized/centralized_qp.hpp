#pragma once
// The centralized convexified QP (docs/design.md §3), the form every baseline solves:
//
//   minimize ½ zᵀ P z + qᵀ z + constant
//   subject to row_lower ≤ A z ≤ row_upper,   var_lower ≤ z ≤ var_upper
//
// Variables, agent after agent, stage-interleaved: [u_0, x_1, u_1, x_2, …, u_T−1, x_T]
// (x_0 is fixed by the initial state and is not a variable). Rows: the dynamics of
// every agent as equalities, then one row per (pair, step t = 1..T):
//   n_e,tᵀ C_i x_i,t − n_e,tᵀ C_j x_j,t ≥ d_safe.

#include <Eigen/SparseCore>
#include <string>
#include <vector>

#include "turboadmm/convexification/linearization.hpp"

namespace turboadmm {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

struct SparseQP {
  SparseMatrix P;  // symmetric, both triangles stored
  Vector q;
  double constant = 0.0;
  SparseMatrix A;
  Vector row_lower, row_upper;  // ±inf allowed
  Vector var_lower, var_upper;  // ±inf allowed
  std::vector<std::string> var_names;  // optional (QPS export); empty or one per variable
  std::vector<std::string> row_names;  // optional; empty or one per row

  int num_variables() const { return static_cast<int>(q.size()); }
  int num_rows() const { return static_cast<int>(A.rows()); }
  double objective(const Vector& z) const;
};

// Where each agent's variables and rows live in the centralized QP.
class QpLayout {
 public:
  explicit QpLayout(const Problem& problem);

  int num_variables() const { return num_variables_; }
  int num_dynamics_rows() const { return num_dynamics_rows_; }
  int num_pair_rows() const { return num_pair_rows_; }
  int horizon() const { return horizon_; }

  int input_index(int agent, int t) const;   // first entry of u_t, t = 0..T−1
  int state_index(int agent, int t) const;   // first entry of x_t, t = 1..T
  int dynamics_row(int agent, int t) const;  // first row of x_t+1 = A x_t + B u_t
  int pair_row(int pair, int t) const;       // row of pair `pair` at step t = 1..T

 private:
  std::vector<int> var_offset_, row_offset_, state_dim_, input_dim_;
  int num_variables_ = 0, num_dynamics_rows_ = 0, num_pair_rows_ = 0, horizon_ = 0;
};

// Builds the QP once per problem and refreshes only the pair rows (values of A) for each
// new linearization, so the sparsity pattern never changes between SQP iterations. The
// problem must outlive the builder. `collision_margin` (m, ≥ 0) raises the pair rows' lower
// bound to d_safe + margin, so that a solver stopping at a loose primal tolerance still
// returns positions that keep d_safe (the ADMM backend does the same, AdmmSettings).
class CentralizedQpBuilder {
 public:
  explicit CentralizedQpBuilder(const Problem& problem, double collision_margin = 0.0);

  const SparseQP& update(const Linearization& linearization);
  const SparseQP& qp() const { return qp_; }
  const QpLayout& layout() const { return layout_; }

  Trajectory unpack(const Vector& z) const;  // adds x_0 from the problem
  Vector pack(const Trajectory& trajectory) const;

 private:
  const Problem& problem_;
  QpLayout layout_;
  SparseQP qp_;
  // One per nonzero of the pair rows.
  struct PairEntry {
    int slot;       // index into qp_.A.valuePtr()
    int pair;       // index into problem.pairs
    int step;       // t = 1..T
    int agent;      // whose position the entry multiplies
    int column;     // state column c: the value is ±n_e,tᵀ C_agent.col(c)
    double sign;    // +1 for agent i, −1 for agent j
  };
  std::vector<PairEntry> pair_entries_;
};

// One-shot convenience: the QP for `linearization`.
SparseQP build_centralized_qp(const Problem& problem, const Linearization& linearization);

}  // namespace turboadmm
