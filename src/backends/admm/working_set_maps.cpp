#include "backends/admm/working_set_maps.hpp"

#include <Eigen/Cholesky>
#include <algorithm>

namespace turboadmm::detail {

namespace {
constexpr double kTolerance = 1e-9;  // primal feasibility and multiplier signs, absolute
}

void WorkingSetMaps::reset(const CondensedQpView& qp, const Matrix& G, const Vector& g_c) {
  qp_ = qp;
  G_ = G;
  g_c_ = g_c;
  HinvG_.noalias() = *qp.Hinv * G;
  Hinv_gc_.noalias() = *qp.Hinv * g_c;
  maps_.clear();
}

bool WorkingSetMaps::contains(const WorkingSetKey& key) const {
  return std::any_of(maps_.begin(), maps_.end(), [&](const Map& m) { return m.key == key; });
}

void WorkingSetMaps::anchor_map(Map& map, const Anchor& anchor) {
  if (anchor.s0 == nullptr) return;
  const Eigen::Index nV = anchor.u0->size();
  map.s0 = *anchor.s0;
  map.v0.head(nV) = *anchor.u0;
  for (size_t k = 0; k < map.active.size(); ++k) map.v0[nV + static_cast<Eigen::Index>(k)] = (*anchor.y0)[map.active[k]];
}

bool WorkingSetMaps::insert(const WorkingSetKey& key, const Anchor& anchor) {
  const auto found = std::find_if(maps_.begin(), maps_.end(), [&](const Map& m) { return m.key == key; });
  if (found != maps_.end()) {
    std::rotate(maps_.begin(), found, found + 1);
    anchor_map(maps_.front(), anchor);
    return true;
  }
  const Matrix& Hinv = *qp_.Hinv;
  const RowMajorMatrix& Gamma = *qp_.Gamma;
  const int nV = static_cast<int>(Hinv.rows()), nC = static_cast<int>(Gamma.rows());
  Map map;
  map.key = key;
  std::vector<int> bounds, rows;  // the active ones
  for (int i = 0; i < nV; ++i)
    if (key[i] != 0) bounds.push_back(i);
  for (int r = 0; r < nC; ++r)
    if (key[nV + r] != 0) rows.push_back(r);
  const int nw = static_cast<int>(bounds.size() + rows.size());
  const Eigen::Index dim = G_.cols();
  // Row r of Γ (the state component r % n at step r / n + 1) is zero past its first
  // (r / n + 1)·m_u columns: its products stop there. X = H⁻¹Awᵀ, XᵀG = Aw H⁻¹G and Xᵀg_c =
  // Aw H⁻¹g_c come from the cached H⁻¹, H⁻¹G, H⁻¹g_c: bounds pick their rows, rows combine
  // the first columns' rows.
  const auto row_length = [&](int r) { return std::min(nV, (r / qp_.state_dim + 1) * qp_.input_dim); };
  for (int i : bounds) map.active.push_back(i);
  for (int r : rows) map.active.push_back(nV + r);
  Matrix X(nV, nw), XtG(nw, dim);
  Vector bw(nw), Xtgc(nw);
  int k = 0;
  for (int i : bounds) {
    X.col(k) = Hinv.col(i);
    XtG.row(k) = HinvG_.row(i);
    Xtgc[k] = Hinv_gc_[i];
    bw[k] = key[i] < 0 ? (*qp_.lb)[i] : (*qp_.ub)[i];
    map.sign.push_back((*qp_.lb)[i] == (*qp_.ub)[i] ? 0 : (key[i] < 0 ? 1 : -1));
    ++k;
  }
  for (int r : rows) {
    const int len = row_length(r);
    const auto gamma_r = Gamma.row(r).head(len);
    X.col(k).noalias() = Hinv.leftCols(len) * gamma_r.transpose();
    XtG.row(k).noalias() = gamma_r * HinvG_.topRows(len);
    Xtgc[k] = gamma_r.dot(Hinv_gc_.head(len));
    bw[k] = key[nV + r] < 0 ? (*qp_.lbA)[r] : (*qp_.ubA)[r];
    map.sign.push_back((*qp_.lbA)[r] == (*qp_.ubA)[r] ? 0 : (key[nV + r] < 0 ? 1 : -1));
    ++k;
  }
  map.F.resize(nV + nw, dim);
  map.v0.resize(nV + nw);
  map.s0.setZero(dim);
  // u = X λ − H⁻¹ g, λ = S⁻¹(bw + Xᵀ g): with g = g_c + G s,
  //   ∂λ/∂s = S⁻¹ XᵀG, λ(0) = S⁻¹(bw + Xᵀ g_c), ∂u/∂s = X ∂λ/∂s − H⁻¹G, u(0) = X λ(0) − H⁻¹ g_c.
  if (nw > 0) {
    Matrix S(nw, nw);  // Aw X: rows of X (bounds) or Γ_r X (rows)
    k = 0;
    for (int i : bounds) S.row(k++) = X.row(i);
    for (int r : rows) {
      const int len = row_length(r);
      S.row(k++).noalias() = Gamma.row(r).head(len) * X.topRows(len);
    }
    const Eigen::LLT<Matrix> schur(0.5 * (S + S.transpose()));
    if (schur.info() != Eigen::Success) return false;  // dependent constraints
    auto dlam = map.F.bottomRows(nw);
    auto lam0 = map.v0.tail(nw);
    dlam = XtG;
    schur.solveInPlace(dlam);
    lam0 = bw + Xtgc;
    schur.solveInPlace(lam0);
    map.F.topRows(nV) = -HinvG_;
    map.F.topRows(nV).noalias() += X * dlam;
    map.v0.head(nV) = -Hinv_gc_;
    map.v0.head(nV).noalias() += X * lam0;
  } else {
    map.F = -HinvG_;
    map.v0 = -Hinv_gc_;
  }
  anchor_map(map, anchor);
  ++built_;
  maps_.insert(maps_.begin(), std::move(map));
  if (size() > capacity_) maps_.pop_back();
  return true;
}

void WorkingSetMaps::map_value(const Map& map, const Eigen::Ref<const Vector>& s) {
  ds_ = s - map.s0;
  v_ = map.v0;
  v_.noalias() += map.F * ds_;
}

// The states from x0 and the inputs of v_; with `check`, false at the first state out of its
// box (the rest is then not rolled out).
bool WorkingSetMaps::roll_out(const AgentBoxes& boxes, bool check) {
  const AgentModel& a = *boxes.agent;
  const int T = boxes.horizon, m = a.input_dim();
  x_.resize(a.state_dim(), T + 1);
  x_.col(0) = a.x0;
  for (int t = 0; t < T; ++t) {
    x_.col(t + 1).noalias() = a.A * x_.col(t);
    x_.col(t + 1).noalias() += a.B * v_.segment(t * m, m);
    if (check && (((x_.col(t + 1) - a.x_max).array() > kTolerance).any() ||
                  ((a.x_min - x_.col(t + 1)).array() > kTolerance).any()))
      return false;
  }
  return true;
}

void WorkingSetMaps::evaluate(const Map& map, const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes) {
  map_value(map, s);
  roll_out(boxes, false);
}

bool WorkingSetMaps::answer(const Map& map, const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes) {
  const Eigen::Index nV = qp_.Hinv->rows();
  map_value(map, s);
  for (size_t k = 0; k < map.sign.size(); ++k)
    if (map.sign[k] * v_[nV + static_cast<Eigen::Index>(k)] < -kTolerance) return false;
  const Vector &lb = *qp_.lb, &ub = *qp_.ub;
  for (Eigen::Index i = 0; i < nV; ++i)
    if (v_[i] < lb[i] - kTolerance || v_[i] > ub[i] + kTolerance) return false;
  return roll_out(boxes, true);
}

void WorkingSetMaps::write(const AgentBoxes& boxes, Vector& u, Matrix& states, Matrix& inputs) const {
  const Eigen::Index nV = qp_.Hinv->rows();
  u = v_.head(nV);
  states = x_;
  inputs = u.reshaped(boxes.agent->input_dim(), boxes.horizon);
}

const WorkingSetKey* WorkingSetMaps::solve(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes, Vector& u,
                                           Matrix& states, Matrix& inputs) {
  for (size_t k = 0; k < maps_.size(); ++k) {
    if (!answer(maps_[k], s, boxes)) continue;
    write(boxes, u, states, inputs);
    std::rotate(maps_.begin(), maps_.begin() + static_cast<long>(k), maps_.begin() + static_cast<long>(k) + 1);
    return &maps_.front().key;
  }
  return nullptr;
}

const WorkingSetKey* WorkingSetMaps::predict(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes, int steps,
                                             Vector& u, Matrix& states, Matrix& inputs) {
  const Eigen::Index nV = qp_.Hinv->rows();
  const Vector &lb = *qp_.lb, &ub = *qp_.ub;
  const AgentModel& a = *boxes.agent;
  const int n = a.state_dim();
  for (int step = 0; step < steps && !maps_.empty(); ++step) {
    const Map& map = maps_.front();
    evaluate(map, s, boxes);
    next_key_ = map.key;
    for (size_t k = 0; k < map.active.size(); ++k)  // wrongly signed multipliers leave
      if (map.sign[k] * v_[nV + static_cast<Eigen::Index>(k)] < -kTolerance) next_key_[map.active[k]] = 0;
    for (Eigen::Index i = 0; i < nV; ++i) {  // violated bounds join
      if (map.key[i] != 0) continue;
      if (v_[i] < lb[i] - kTolerance) next_key_[i] = -1;
      if (v_[i] > ub[i] + kTolerance) next_key_[i] = 1;
    }
    for (int t = 0; t < boxes.horizon; ++t)  // violated state rows join
      for (int j = 0; j < n; ++j) {
        const Eigen::Index r = nV + static_cast<Eigen::Index>(t) * n + j;
        if (map.key[r] != 0) continue;
        const double x = x_(j, t + 1);
        if (x < a.x_min[j] - kTolerance) next_key_[r] = -1;
        if (x > a.x_max[j] + kTolerance) next_key_[r] = 1;
      }
    if (next_key_ == map.key || contains(next_key_)) return nullptr;  // no new working set: a cycle
    if (!insert(next_key_, Anchor{})) return nullptr;
    if (answer(maps_.front(), s, boxes)) {
      write(boxes, u, states, inputs);
      return &maps_.front().key;
    }
  }
  return nullptr;
}

}  // namespace turboadmm::detail
