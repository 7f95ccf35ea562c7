#include "turboadmm/backends/centralized/centralized_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
using Triplets = std::vector<Eigen::Triplet<double, int>>;

void add_block(Triplets& out, int row0, int col0, const Matrix& block, double sign = 1.0) {
  for (Eigen::Index c = 0; c < block.cols(); ++c)
    for (Eigen::Index r = 0; r < block.rows(); ++r)
      if (block(r, c) != 0.0) out.emplace_back(row0 + r, col0 + c, sign * block(r, c));
}

// Columns of the state that the position selector reads: the nonzero pattern of a pair row.
std::vector<int> position_columns(const Matrix& C) {
  std::vector<int> cols;
  for (Eigen::Index c = 0; c < C.cols(); ++c)
    if (C.col(c).cwiseAbs().maxCoeff() != 0.0) cols.push_back(static_cast<int>(c));
  return cols;
}

// Index into valuePtr() of the stored entry (row, col) of a compressed column-major matrix.
int slot_of(const SparseMatrix& M, int row, int col) {
  const int* begin = M.innerIndexPtr() + M.outerIndexPtr()[col];
  const int* end = M.innerIndexPtr() + M.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  return static_cast<int>(it - M.innerIndexPtr());
}
}  // namespace

double SparseQP::objective(const Vector& z) const { return 0.5 * z.dot(P * z) + q.dot(z) + constant; }

QpLayout::QpLayout(const Problem& problem, bool elastic) : QpLayout(problem, plan_obstacle_rows(problem), elastic) {}

QpLayout::QpLayout(const Problem& problem, const std::vector<ObstacleRows>& obstacle_plan, bool elastic)
    : horizon_(problem.horizon), elastic_(elastic) {
  for (const auto& a : problem.agents) {
    var_offset_.push_back(num_agent_variables_);
    row_offset_.push_back(num_dynamics_rows_);
    state_dim_.push_back(a.state_dim());
    input_dim_.push_back(a.input_dim());
    num_agent_variables_ += horizon_ * (a.state_dim() + a.input_dim());
    num_dynamics_rows_ += horizon_ * a.state_dim();
  }
  num_pair_rows_ = static_cast<int>(problem.pairs.size()) * horizon_;
  obstacle_offset_.assign(problem.agents.size(), 0);
  for (std::size_t i = 0; i < obstacle_plan.size(); ++i) {
    obstacle_offset_[i] = num_obstacle_rows_;
    num_obstacle_rows_ += obstacle_plan[i].size();
  }
}

int QpLayout::input_index(int agent, int t) const {
  return var_offset_[agent] + t * (state_dim_[agent] + input_dim_[agent]);
}

int QpLayout::state_index(int agent, int t) const { return input_index(agent, t - 1) + input_dim_[agent]; }

int QpLayout::dynamics_row(int agent, int t) const { return row_offset_[agent] + t * state_dim_[agent]; }

int QpLayout::pair_row(int pair, int t) const { return num_dynamics_rows_ + pair * horizon_ + (t - 1); }

int QpLayout::slack_index(int pair, int t) const { return num_agent_variables_ + pair * horizon_ + (t - 1); }

int QpLayout::obstacle_row(int agent, int k) const {
  return num_dynamics_rows_ + num_pair_rows_ + obstacle_offset_[agent] + k;
}

CentralizedQpBuilder::CentralizedQpBuilder(const Problem& problem, double collision_margin)
    : problem_(problem),
      collision_margin_(collision_margin),
      obstacle_plan_(plan_obstacle_rows(problem)),
      layout_(problem, obstacle_plan_, false) {
  if (!(collision_margin >= 0.0) || !std::isfinite(collision_margin))
    throw InvalidInputError("collision_margin", "must be finite and >= 0");
  build(false);
}

void CentralizedQpBuilder::build(bool elastic) {
  const Problem& problem = problem_;
  layout_ = QpLayout(problem, obstacle_plan_, elastic);
  qp_ = SparseQP{};
  pair_entries_.clear();
  obstacle_entries_.clear();
  const int T = problem.horizon;
  const int nv = layout_.num_variables();
  const int nrows = layout_.num_rows();
  qp_.q = Vector::Zero(nv);
  qp_.var_lower = Vector::Constant(nv, -kInf);
  qp_.var_upper = Vector::Constant(nv, kInf);
  qp_.row_lower = Vector::Zero(nrows);
  qp_.row_upper = Vector::Zero(nrows);
  qp_.var_names.resize(nv);
  qp_.row_names.resize(nrows);

  Triplets P, A;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    const int n = a.state_dim(), m = a.input_dim();
    const std::string tag = "a" + std::to_string(i);
    const Vector dx0 = a.x0 - a.reference.col(0);
    qp_.constant += 0.5 * dx0.dot(a.Q * dx0);
    for (int t = 0; t < T; ++t) {
      const int iu = layout_.input_index(i, t), ix = layout_.state_index(i, t + 1);
      const Matrix& W = (t + 1 == T) ? a.Q_T : a.Q;  // weight of x_t+1
      const Vector& r = a.reference.col(t + 1);
      add_block(P, iu, iu, a.R);
      add_block(P, ix, ix, W);
      qp_.q.segment(ix, n) = -W * r;
      qp_.constant += 0.5 * r.dot(W * r);
      qp_.var_lower.segment(iu, m) = a.u_min;
      qp_.var_upper.segment(iu, m) = a.u_max;
      qp_.var_lower.segment(ix, n) = a.x_min;
      qp_.var_upper.segment(ix, n) = a.x_max;
      for (int k = 0; k < m; ++k) qp_.var_names[iu + k] = tag + "_u" + std::to_string(t) + "_" + std::to_string(k);
      for (int k = 0; k < n; ++k) qp_.var_names[ix + k] = tag + "_x" + std::to_string(t + 1) + "_" + std::to_string(k);

      // x_t+1 − A x_t − B u_t = 0, with the known x_0 moved to the right-hand side.
      const int row = layout_.dynamics_row(i, t);
      add_block(A, row, ix, Matrix::Identity(n, n));
      add_block(A, row, iu, a.B, -1.0);
      if (t > 0) add_block(A, row, layout_.state_index(i, t), a.A, -1.0);
      const Vector rhs = (t == 0) ? Vector(a.A * a.x0) : Vector::Zero(n);
      qp_.row_lower.segment(row, n) = rhs;
      qp_.row_upper.segment(row, n) = rhs;
      for (int k = 0; k < n; ++k)
        qp_.row_names[row + k] = "dyn_" + tag + "_t" + std::to_string(t) + "_" + std::to_string(k);
    }
  }

  // Pair rows get a placeholder 1.0 in every slot a normal can touch, so the pattern is
  // fixed once; update() writes the normals into those slots.
  std::vector<std::vector<int>> pos_cols;
  for (const auto& a : problem.agents) pos_cols.push_back(position_columns(a.C));
  for (int e = 0; e < static_cast<int>(problem.pairs.size()); ++e) {
    const auto& pair = problem.pairs[e];
    for (int t = 1; t <= T; ++t) {
      const int row = layout_.pair_row(e, t);
      for (int agent : {pair.i, pair.j})
        for (int c : pos_cols[agent]) A.emplace_back(row, layout_.state_index(agent, t) + c, 1.0);
      qp_.row_lower(row) = problem.pair_distance(pair) + collision_margin_;
      qp_.row_upper(row) = kInf;
      const std::string tag = std::to_string(pair.i) + "_" + std::to_string(pair.j) + "_t" + std::to_string(t);
      qp_.row_names[row] = "pair_" + tag;
      if (!elastic) continue;
      const int slack = layout_.slack_index(e, t);
      A.emplace_back(row, slack, 1.0);
      qp_.var_lower(slack) = 0.0;  // q(slack) is the weight, written by update()
      qp_.var_names[slack] = "slack_" + tag;
    }
  }
  add_obstacle_rows(A);

  qp_.P.resize(nv, nv);
  qp_.P.setFromTriplets(P.begin(), P.end());
  qp_.P.makeCompressed();
  qp_.A.resize(nrows, nv);
  qp_.A.setFromTriplets(A.begin(), A.end());
  qp_.A.makeCompressed();

  for (int e = 0; e < static_cast<int>(problem.pairs.size()); ++e) {
    const auto& pair = problem.pairs[e];
    for (int t = 1; t <= T; ++t) {
      const int row = layout_.pair_row(e, t);
      for (int agent : {pair.i, pair.j})
        for (int c : pos_cols[agent])
          pair_entries_.push_back({slot_of(qp_.A, row, layout_.state_index(agent, t) + c), e, t, agent, c,
                                   agent == pair.i ? 1.0 : -1.0});
    }
  }
  record_obstacle_slots(pos_cols);
  // Explicit zeros keep the pattern.
  for (const auto& entry : pair_entries_) qp_.A.valuePtr()[entry.slot] = 0.0;
  for (const auto& entry : obstacle_entries_) qp_.A.valuePtr()[entry.slot] = 0.0;
}

// Placeholders in every slot a normal can touch (as for the pairs); update() writes the normals
// and the lower bounds, which move with the linearization (the obstacle's extent along n).
void CentralizedQpBuilder::add_obstacle_rows(Triplets& A) {
  for (std::size_t i = 0; i < obstacle_plan_.size(); ++i) {
    const ObstacleRows& plan = obstacle_plan_[i];
    const int agent = static_cast<int>(i);
    const std::vector<int> cols = position_columns(problem_.agents[i].C);
    for (int k = 0; k < plan.size(); ++k) {
      const int row = layout_.obstacle_row(agent, k), x = layout_.state_index(agent, plan.step[k]);
      for (int c : cols) A.emplace_back(row, x + c, 1.0);
      qp_.row_lower(row) = -kInf;  // no constraint until a linearization sets it
      qp_.row_upper(row) = kInf;
      qp_.row_names[row] = "obstacle_a" + std::to_string(agent) + "_o" + std::to_string(plan.obstacle[k]) + "_t" +
                           std::to_string(plan.step[k]);
    }
  }
}

void CentralizedQpBuilder::record_obstacle_slots(const std::vector<std::vector<int>>& position_columns) {
  for (std::size_t i = 0; i < obstacle_plan_.size(); ++i)
    for (int k = 0; k < obstacle_plan_[i].size(); ++k) {
      const int agent = static_cast<int>(i), row = layout_.obstacle_row(agent, k);
      const int x = layout_.state_index(agent, obstacle_plan_[i].step[k]);
      for (int c : position_columns[i]) obstacle_entries_.push_back({slot_of(qp_.A, row, x + c), agent, k, c});
    }
}

void CentralizedQpBuilder::check_obstacle_rows(const Linearization& lin) const {
  const auto mismatch = [](const std::string& what) {
    throw InvalidInputError("linearization.obstacle_rows",
                            what + ": not the rows plan_obstacle_rows(problem) gives (linearize_pairs fills them)");
  };
  if (lin.obstacle_rows.size() != obstacle_plan_.size())
    mismatch(std::to_string(lin.obstacle_rows.size()) + " agents' rows for " +
             std::to_string(obstacle_plan_.size()) + " planned");
  const int d = problem_.position_dim();
  for (std::size_t i = 0; i < obstacle_plan_.size(); ++i) {
    const ObstacleRows& have = lin.obstacle_rows[i];
    const ObstacleRows& plan = obstacle_plan_[i];
    if (have.obstacle != plan.obstacle || have.step != plan.step || have.normals.rows() != d ||
        have.normals.cols() != plan.size() || have.offsets.size() != plan.size())
      mismatch("agent " + std::to_string(i) + "'s rows differ");
  }
}

const SparseQP& CentralizedQpBuilder::update(const Linearization& lin) {
  check_obstacle_rows(lin);
  if (lin.is_elastic() != layout_.is_elastic()) {
    build(lin.is_elastic());
    ++revision_;
  }
  for (const PairEntry& entry : pair_entries_)
    qp_.A.valuePtr()[entry.slot] =
        entry.sign * lin.normals[entry.pair].col(entry.step - 1).dot(problem_.agents[entry.agent].C.col(entry.column));
  for (const ObstacleEntry& entry : obstacle_entries_)
    qp_.A.valuePtr()[entry.slot] =
        lin.obstacle_rows[entry.agent].normals.col(entry.row).dot(problem_.agents[entry.agent].C.col(entry.column));
  for (std::size_t i = 0; i < obstacle_plan_.size(); ++i)
    for (int k = 0; k < obstacle_plan_[i].size(); ++k)
      qp_.row_lower(layout_.obstacle_row(static_cast<int>(i), k)) = lin.obstacle_rows[i].offsets[k] + collision_margin_;
  if (layout_.is_elastic())
    qp_.q.tail(layout_.num_pair_rows()).setConstant(lin.elastic_weight);
  return qp_;
}

Trajectory CentralizedQpBuilder::unpack(const Vector& z) const {
  Trajectory traj;
  const int T = problem_.horizon;
  for (int i = 0; i < problem_.num_agents(); ++i) {
    const auto& a = problem_.agents[i];
    Matrix x(a.state_dim(), T + 1), u(a.input_dim(), T);
    x.col(0) = a.x0;
    for (int t = 0; t < T; ++t) {
      u.col(t) = z.segment(layout_.input_index(i, t), a.input_dim());
      x.col(t + 1) = z.segment(layout_.state_index(i, t + 1), a.state_dim());
    }
    traj.states.push_back(std::move(x));
    traj.inputs.push_back(std::move(u));
  }
  return traj;
}

Vector CentralizedQpBuilder::pack(const Trajectory& traj) const {
  Vector z = Vector::Zero(layout_.num_variables());
  for (int i = 0; i < problem_.num_agents(); ++i)
    for (int t = 0; t < problem_.horizon; ++t) {
      z.segment(layout_.input_index(i, t), problem_.agents[i].input_dim()) = traj.inputs[i].col(t);
      z.segment(layout_.state_index(i, t + 1), problem_.agents[i].state_dim()) = traj.states[i].col(t + 1);
    }
  if (layout_.is_elastic()) {  // slacks still zero: A z is the rows' agent part
    const int dyn = layout_.num_dynamics_rows(), rows = layout_.num_pair_rows();
    const Vector shortfall = qp_.row_lower.segment(dyn, rows) - (qp_.A * z).segment(dyn, rows);
    z.tail(rows) = shortfall.cwiseMax(0.0);
  }
  return z;
}

SparseQP build_centralized_qp(const Problem& problem, const Linearization& linearization) {
  CentralizedQpBuilder builder(problem);  // update() adds the slacks of an elastic linearization
  return builder.update(linearization);
}

}  // namespace turboadmm
