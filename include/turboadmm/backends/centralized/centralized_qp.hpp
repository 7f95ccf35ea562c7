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
// Then, when the problem has obstacles, one row per planned obstacle row (plan_obstacle_rows:
// agent after agent, each agent's rows in its plan's order, Linearization::obstacle_rows):
//   n_kᵀ C_i x_i,t ≥ offset_k        (t = step[k], upper +inf)
// with C_i's position columns as its nonzeros. Obstacle rows are hard in both forms, also when
// the pair rows are elastic: an obstacle is static, so no other agent can share a shortfall
// (the conflict the pair slacks resolve), and a half-space built at a position clear of the
// obstacle contains that position, so from a clear linearization point the rows never make the
// QP infeasible. From a point inside an obstacle (a reference through it) they can: the QP then
// reports primal infeasibility, and the SQP loop stops with that status.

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
  // `elastic`: one slack variable per pair row, after every agent variable. The obstacle rows
  // are plan_obstacle_rows(problem)'s.
  explicit QpLayout(const Problem& problem, bool elastic = false);
  // … with the obstacle rows of `obstacle_plan` (plan_obstacle_rows(problem), computed once by
  // the builder: the plan costs a reachability pass).
  QpLayout(const Problem& problem, const std::vector<ObstacleRows>& obstacle_plan, bool elastic);

  int num_variables() const { return num_agent_variables_ + (elastic_ ? num_pair_rows_ : 0); }
  int num_agent_variables() const { return num_agent_variables_; }
  bool is_elastic() const { return elastic_; }
  int num_dynamics_rows() const { return num_dynamics_rows_; }
  int num_pair_rows() const { return num_pair_rows_; }
  int num_obstacle_rows() const { return num_obstacle_rows_; }
  int num_rows() const { return num_dynamics_rows_ + num_pair_rows_ + num_obstacle_rows_; }
  int horizon() const { return horizon_; }

  int input_index(int agent, int t) const;   // first entry of u_t, t = 0..T−1
  int state_index(int agent, int t) const;   // first entry of x_t, t = 1..T
  int dynamics_row(int agent, int t) const;  // first row of x_t+1 = A x_t + B u_t
  int pair_row(int pair, int t) const;       // row of pair `pair` at step t = 1..T
  int slack_index(int pair, int t) const;    // elastic only: the slack of pair_row(pair, t)
  int obstacle_row(int agent, int k) const;  // row of the agent's obstacle row k (its plan's order)

 private:
  std::vector<int> var_offset_, row_offset_, state_dim_, input_dim_, obstacle_offset_;
  int num_agent_variables_ = 0, num_dynamics_rows_ = 0, num_pair_rows_ = 0, num_obstacle_rows_ = 0, horizon_ = 0;
  bool elastic_ = false;
};

// Builds the QP once per problem and refreshes only the pair and obstacle rows (values of A,
// and the obstacle rows' lower bounds) for each new linearization, so the sparsity pattern
// never changes between SQP iterations. The problem must outlive the builder, with the
// parameters it had at construction (the obstacle plan depends on x0: a backend's update()
// builds anew). `collision_margin` (m, ≥ 0) raises the pair rows' lower bound to
// d_safe + margin and the obstacle rows' to offset + margin, so that a solver stopping at a
// loose primal tolerance still returns positions that keep them (the ADMM backend does the
// same for pairs, AdmmSettings).
//
// Elastic rows: the builder starts with hard rows (the layout of the paper's counts). An
// update() whose linearization differs in is_elastic() rebuilds the QP with or without the
// slacks and bumps revision(): a backend that keeps solver state across calls must then
// set up again. An elastic weight that changes between calls only rewrites q in place.
class CentralizedQpBuilder {
 public:
  explicit CentralizedQpBuilder(const Problem& problem, double collision_margin = 0.0);

  // Throws InvalidInputError("linearization.obstacle_rows") when the linearization's obstacle
  // rows are not the builder's plan (none for a problem with obstacles: they would be dropped).
  const SparseQP& update(const Linearization& linearization);
  const SparseQP& qp() const { return qp_; }
  const QpLayout& layout() const { return layout_; }
  const std::vector<ObstacleRows>& obstacle_plan() const { return obstacle_plan_; }  // normals unset
  int revision() const { return revision_; }  // bumped whenever the structure changes

  Trajectory unpack(const Vector& z) const;  // adds x_0 from the problem; slacks dropped
  // Slacks (elastic) are set to the shortfall of the current pair rows: a feasible point.
  Vector pack(const Trajectory& trajectory) const;

 private:
  void build(bool elastic);
  void add_obstacle_rows(std::vector<Eigen::Triplet<double, int>>& A);
  void record_obstacle_slots(const std::vector<std::vector<int>>& position_columns);
  void check_obstacle_rows(const Linearization& linearization) const;

  const Problem& problem_;
  double collision_margin_;
  std::vector<ObstacleRows> obstacle_plan_;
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
  // One per nonzero of the obstacle rows: the value is n_kᵀ C_agent.col(column).
  struct ObstacleEntry {
    int slot;    // index into qp_.A.valuePtr()
    int agent;
    int row;     // k: the agent's obstacle row
    int column;  // state column
  };
  std::vector<ObstacleEntry> obstacle_entries_;
};

// One-shot convenience: the QP for `linearization`.
SparseQP build_centralized_qp(const Problem& problem, const Linearization& linearization);

}  // namespace turboadmm
