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
// Elastic form (Linearization::is_elastic(), docs/design.md §2.2): after all agent
// variables, one slack s_e,t ≥ 0 per pair row, the row reads
//   n_e,tᵀ C_i x_i,t − n_e,tᵀ C_j x_j,t + s_e,t ≥ d_safe,
// and the objective gains elastic_weight·Σ s_e,t. With hard rows there are no slacks.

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
  // `elastic`: one slack variable per pair row, after every agent variable.
  explicit QpLayout(const Problem& problem, bool elastic = false);

  int num_variables() const { return num_agent_variables_ + (elastic_ ? num_pair_rows_ : 0); }
  int num_agent_variables() const { return num_agent_variables_; }
  bool is_elastic() const { return elastic_; }
  int num_dynamics_rows() const { return num_dynamics_rows_; }
  int num_pair_rows() const { return num_pair_rows_; }
  int horizon() const { return horizon_; }

  int input_index(int agent, int t) const;   // first entry of u_t, t = 0..T−1
  int state_index(int agent, int t) const;   // first entry of x_t, t = 1..T
  int dynamics_row(int agent, int t) const;  // first row of x_t+1 = A x_t + B u_t
  int pair_row(int pair, int t) const;       // row of pair `pair` at step t = 1..T
  int slack_index(int pair, int t) const;    // elastic only: the slack of pair_row(pair, t)

 private:
  std::vector<int> var_offset_, row_offset_, state_dim_, input_dim_;
  int num_agent_variables_ = 0, num_dynamics_rows_ = 0, num_pair_rows_ = 0, horizon_ = 0;
  bool elastic_ = false;
};

// Builds the QP once per problem and refreshes only the pair rows (values of A) for each
// new linearization, so the sparsity pattern never changes between SQP iterations. The
// problem must outlive the builder. `collision_margin` (m, ≥ 0) raises the pair rows' lower
// bound to d_safe + margin, so that a solver stopping at a loose primal tolerance still
// returns positions that keep d_safe (the ADMM backend does the same, AdmmSettings).
//
// Elastic rows: the builder starts with hard rows (the layout of the paper's counts). An
// update() whose linearization differs in is_elastic() rebuilds the QP with or without the
// slacks and bumps revision(): a backend that keeps solver state across calls must then
// set up again. An elastic weight that changes between calls only rewrites q in place.
class CentralizedQpBuilder {
 public:
  explicit CentralizedQpBuilder(const Problem& problem, double collision_margin = 0.0);

  const SparseQP& update(const Linearization& linearization);
  const SparseQP& qp() const { return qp_; }
  const QpLayout& layout() const { return layout_; }
  int revision() const { return revision_; }  // bumped whenever the structure changes

  Trajectory unpack(const Vector& z) const;  // adds x_0 from the problem; slacks dropped
  // Slacks (elastic) are set to the shortfall of the current pair rows: a feasible point.
  Vector pack(const Trajectory& trajectory) const;

 private:
  void build(bool elastic);

  const Problem& problem_;
  double collision_margin_;
  QpLayout layout_;
  SparseQP qp_;
  int revision_ = 0;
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
