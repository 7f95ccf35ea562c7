#include "backends/admm/working_set_maps.hpp"

#include "common/vector_kernels.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace turboadmm::detail {

namespace {

constexpr double kTolerance = 1e-9;  // primal feasibility and multiplier signs, absolute
constexpr double kRelativePivot = 1e-9;  // a joining constraint's pivot below: implied by the others

// Row r of Γ (the state component r % n at step r / n + 1) is zero past its first
// (r / n + 1)·m_u columns: its products stop there.
int row_length(const CondensedQpView& qp, int nV, int r) {
  const int boxes = qp.box_rows();
  if (r >= boxes) return (*qp.extra_lengths)[static_cast<size_t>(r - boxes)];
  return std::min(nV, (r / qp.state_dim + 1) * qp.input_dim);
}

}  // namespace

void WorkingSetMaps::reset(const CondensedQpView& qp) {
  qp_ = qp;
  maps_.clear();
  answered_ = nullptr;
  input_lo_ = qp.lb->array() - kTolerance;  // the certificate's input boxes, tolerance included
  input_hi_ = qp.ub->array() + kTolerance;
  row_columns_.resize(qp.Hinv->rows(), qp.Gamma->rows());  // allocates only for a new size
  row_column_ready_.assign(static_cast<size_t>(qp.Gamma->rows()), 0);
  const int nV = static_cast<int>(qp.Hinv->rows());
  if (factor_.capacity() != nV) {  // a working set has at most nV independent constraints
    factor_.reserve(nV);
    work_.active.reserve(nV);
    work_.sign.reserve(nV);
    work_bw_.assign(static_cast<size_t>(nV) + 1, 0.0);
    lam_.assign(static_cast<size_t>(nV) + 1, 0.0);
    r_.resize(nV);
    z_.resize(nV);
    u_.resize(nV);
    gram_column_.assign(static_cast<size_t>(nV) + 1, 0.0);
  }
  factor_.clear();
}

void WorkingSetMaps::follow_bounds() {
  for (Map& map : maps_) {
    for (size_t k = 0; k < map.active.size(); ++k) {
      const int id = map.active[k];
      map.bw[static_cast<Eigen::Index>(k)] = constraint_bound(id, map.key[static_cast<size_t>(id)]);
    }
    map.anchored = false;
  }
}

bool WorkingSetMaps::contains(const WorkingSetKey& key) const {
  return std::any_of(maps_.begin(), maps_.end(), [&](const Map& m) { return m.key == key; });
}

void WorkingSetMaps::anchor_map(Map& map, const Anchor& anchor) {
  if (anchor.s0 == nullptr) return;
  value(map, *anchor.s0, nullptr);
  const Eigen::Index nV = qp_.Hinv->rows();
  map.s0 = *anchor.s0;
  map.u0 = v_.head(nV);
  map.lam0 = v_.tail(v_.size() - nV);
  map.anchored = true;
}

const double* WorkingSetMaps::column(int id) {
  const int nV = static_cast<int>(qp_.Hinv->rows());
  if (id < nV) return qp_.Hinv->col(id).data();
  const int r = id - nV;
  if (!row_column_ready_[r]) {
    const int len = row_length(qp_, nV, r);
    row_columns_.col(r).noalias() = qp_.Hinv->leftCols(len) * qp_.Gamma->row(r).head(len).transpose();
    row_column_ready_[r] = 1;
  }
  return row_columns_.col(r).data();
}

double WorkingSetMaps::constraint_dot(int id, const Vector& v) const {
  const int nV = static_cast<int>(qp_.Hinv->rows());
  if (id < nV) return v[id];
  const int len = row_length(qp_, nV, id - nV);
  return qp_.Gamma->row(id - nV).head(len).dot(v.head(len));
}

double WorkingSetMaps::constraint_bound(int id, signed char side) const {
  const int nV = static_cast<int>(qp_.Hinv->rows());
  if (id < nV) return side < 0 ? (*qp_.lb)[id] : (*qp_.ub)[id];
  return side < 0 ? (*qp_.lbA)[id - nV] : (*qp_.ubA)[id - nV];
}

void WorkingSetMaps::push_active(int id, signed char side) {
  const int nw = static_cast<int>(work_.active.size());
  const double lo = constraint_bound(id, -1), hi = constraint_bound(id, 1);
  work_.active.push_back(id);
  work_.sign.push_back(lo == hi ? 0 : (side < 0 ? 1 : -1));
  work_bw_[nw] = side < 0 ? lo : hi;
}

// Bounds pick entries of H⁻¹ or of a row's column; two rows, Γ_a (zero past its length) times
// the other's column.
double WorkingSetMaps::gram(int a, int b) const {
  const int nV = static_cast<int>(qp_.Hinv->rows());
  if (a < nV && b < nV) return (*qp_.Hinv)(a, b);
  if (a < nV) return row_columns_(a, b - nV);
  if (b < nV) return row_columns_(b, a - nV);
  if (row_length(qp_, nV, a - nV) > row_length(qp_, nV, b - nV)) std::swap(a, b);
  const int r = a - nV, len = row_length(qp_, nV, r);
  return qp_.Gamma->row(r).head(len).dot(row_columns_.col(b - nV).head(len));
}

void WorkingSetMaps::fill_gram_column(int id) {
  column(id);
  const int nw = static_cast<int>(work_.active.size());
  for (int k = 0; k < nw; ++k) gram_column_[k] = gram(work_.active[k], id);
  gram_column_[nw] = gram(id, id);
}

bool WorkingSetMaps::join(int id, signed char side) {
  fill_gram_column(id);
  if (!factor_.append(gram_column_.data(), kRelativePivot)) return false;
  push_active(id, side);
  return true;
}

void WorkingSetMaps::leave(int k) {
  factor_.remove(k);
  work_.active.erase(work_.active.begin() + k);
  work_.sign.erase(work_.sign.begin() + k);
  const int nw = static_cast<int>(work_.active.size());
  for (int j = k; j < nw; ++j) work_bw_[j] = work_bw_[j + 1];
}

void WorkingSetMaps::load(const Map& map) {
  work_.active = map.active;  // no allocation: work_ was reserved for nV constraints
  work_.sign = map.sign;
  for (size_t k = 0; k < map.active.size(); ++k) work_bw_[k] = map.bw[static_cast<Eigen::Index>(k)];
  factor_.assign_lower(map.L);
}

bool WorkingSetMaps::load(const WorkingSetKey& key) {
  work_.active.clear();
  work_.sign.clear();
  factor_.clear();
  for (size_t id = 0; id < key.size(); ++id)
    if (key[id] != 0 && !join(static_cast<int>(id), key[id])) return false;
  return true;
}

// λ = S⁻¹(bw + Aw H⁻¹g(s)), u = −H⁻¹g(s) + Σ_k λ_k H⁻¹a_k, from the factor and the columns.
void WorkingSetMaps::work_value() {
  const Eigen::Index nV = qp_.Hinv->rows();
  const int nw = static_cast<int>(work_.active.size());
  v_.resize(nV + nw);
  double* lam = v_.data() + nV;
  for (int k = 0; k < nw; ++k) lam[k] = work_bw_[k] + constraint_dot(work_.active[k], qs_);
  factor_.solve_in_place(lam);
  v_.head(nV) = -qs_;
  for (int k = 0; k < nw; ++k) v_.head(nV) += lam[k] * Eigen::Map<const Vector>(column(work_.active[k]), nV);
}

void WorkingSetMaps::insert_work(const WorkingSetKey& key, const Eigen::Ref<const Vector>* s) {
  const Eigen::Index nV = qp_.Hinv->rows();
  const int nw = static_cast<int>(work_.active.size());
  Map map;
  static_cast<Constraints&>(map) = work_;
  map.X.resize(nV, nw);
  for (int k = 0; k < nw; ++k) map.X.col(k) = Eigen::Map<const Vector>(column(work_.active[k]), nV);
  factor_.copy_lower(map.L);
  map.bw = Eigen::Map<const Vector>(work_bw_.data(), nw);
  map.key = key;
  if (s != nullptr) {
    map.s0 = *s;
    map.u0 = v_.head(nV);
    map.lam0 = v_.segment(nV, nw);
    map.anchored = true;
  }
  ++built_;
  maps_.insert(maps_.begin(), std::move(map));
  if (size() > capacity_) maps_.pop_back();
}

bool WorkingSetMaps::insert(const WorkingSetKey& key, const Anchor& anchor) {
  const auto found = std::find_if(maps_.begin(), maps_.end(), [&](const Map& m) { return m.key == key; });
  if (found != maps_.end()) {
    std::rotate(maps_.begin(), found, found + 1);
    anchor_map(maps_.front(), anchor);
    return true;
  }
  if (!load(key)) return false;
  insert_work(key, nullptr);
  anchor_map(maps_.front(), anchor);
  return true;
}

namespace {

// x ← (L Lᵀ)⁻¹ x for a dense lower-triangular L (nw × nw, nw the few active constraints): plain
// loops, where Eigen's dynamic-size triangular solves cost ~10× their flops at these sizes.
void solve_with_factor(const Matrix& L, double* x) {
  const Eigen::Index nw = L.rows();
  for (Eigen::Index i = 0; i < nw; ++i) {  // L y = x
    double v = x[i];
    for (Eigen::Index k = 0; k < i; ++k) v -= L(i, k) * x[k];
    x[i] = v / L(i, i);
  }
  for (Eigen::Index i = nw - 1; i >= 0; --i) {  // Lᵀ x = y
    x[i] /= L(i, i);
    const double xi = x[i];
    for (Eigen::Index k = 0; k < i; ++k) x[k] -= L(i, k) * xi;
  }
}

}  // namespace

// λ(s) = S⁻¹(bw + Aw H⁻¹g(s)), u(s) = Xλ(s) − H⁻¹g(s); anchored: the same for the change
// from s0 (bw drops out), added to (u0, λ0).
void WorkingSetMaps::value(const System& w, const Eigen::Ref<const Vector>& s, const Map* anchor) {
  const int nV = static_cast<int>(qp_.Hinv->rows());
  const int nw = static_cast<int>(w.active.size());
  const Matrix& HinvG = *qp_.HinvG;
  const kernels::Kernels& simd = kernels::active();  // the dense products: portable or AVX2
  q_.resize(nV);
  if (anchor != nullptr) {
    ds_ = s - anchor->s0;
    simd.matvec(nV, HinvG.cols(), HinvG.data(), HinvG.rows(), ds_.data(), q_.data(), false);
  } else {
    q_ = *qp_.Hinv_gc;
    simd.matvec(nV, HinvG.cols(), HinvG.data(), HinvG.rows(), s.data(), q_.data(), true);
  }
  v_.resize(nV + nw);
  auto lam = v_.tail(nw);
  for (int k = 0; k < nw; ++k) lam[k] = constraint_dot(w.active[k], q_);
  if (anchor == nullptr) lam += w.bw;
  solve_with_factor(w.L, lam.data());
  v_.head(nV) = -q_;
  if (nw > 0) simd.matvec(nV, nw, w.X.data(), w.X.rows(), lam.data(), v_.data(), true);
  if (anchor != nullptr) {
    v_.head(nV) += anchor->u0;
    lam += anchor->lam0;
  }
}

void WorkingSetMaps::map_value(const Map& map, const Eigen::Ref<const Vector>& s) {
  value(map, s, map.anchored ? &map : nullptr);
}

void independent_subset(const Matrix& S, double relative_pivot, Matrix& chol, std::vector<int>& kept) {
  const int nw = static_cast<int>(S.rows());
  chol.resize(nw, nw);  // no allocation once it has held the largest S
  kept.clear();
  for (int k = 0; k < nw; ++k) {
    const int q_end = static_cast<int>(kept.size());
    double d = S(k, k);
    for (int q = 0; q < q_end; ++q) {
      double l = S(k, kept[q]);
      for (int r = 0; r < q; ++r) l -= chol(q_end, r) * chol(q, r);
      l /= chol(q, q);
      chol(q_end, q) = l;
      d -= l * l;
    }
    if (S(k, k) > 0.0 && d > relative_pivot * S(k, k)) {
      chol(q_end, q_end) = std::sqrt(d);
      kept.push_back(k);
    }
  }
}

namespace {

// x_t+1 = A x_t + B u_t from x0 into x (n × (T+1)); with `check`, false at the first state out
// of its box (the rest is then not rolled out). N, M > 0: sizes fixed at compile time (the
// double and single integrators), so that each step is a few register operations instead of
// two dynamic-size products: this runs for every map answer of every agent, every iteration.
template <int N, int M>
bool roll_out_states(const AgentModel& a, int T, const double* u, Matrix& x, bool check) {
  using StateMatrix = Eigen::Matrix<double, N, N>;
  using InputMatrix = Eigen::Matrix<double, N, M>;
  using State = Eigen::Matrix<double, N, 1>;
  const StateMatrix A = a.A;
  const InputMatrix B = a.B;
  const State lo = a.x_min.array() - kTolerance, hi = a.x_max.array() + kTolerance;
  State xt = a.x0;
  x.col(0) = xt;
  for (int t = 0; t < T; ++t) {
    xt = A * xt + B * Eigen::Map<const Eigen::Matrix<double, M, 1>>(u + t * M);
    x.col(t + 1) = xt;
    if (check && ((xt.array() > hi.array()).any() || (xt.array() < lo.array()).any())) return false;
  }
  return true;
}

#if defined(__SSE2__)
// The 2-D double integrator's rollout in SSE2 registers (a state is two of them): the same
// operations in the same order as Eigen's fixed-size product above, so bitwise equal results,
// in half its instructions.
bool roll_out_states_2d(const AgentModel& a, int T, const double* u, Matrix& x, bool check) {
  const double *Ad = a.A.data(), *Bd = a.B.data();
  __m128d A[4][2], B[2][2];
  for (int c = 0; c < 4; ++c) A[c][0] = _mm_loadu_pd(Ad + 4 * c), A[c][1] = _mm_loadu_pd(Ad + 4 * c + 2);
  for (int c = 0; c < 2; ++c) B[c][0] = _mm_loadu_pd(Bd + 4 * c), B[c][1] = _mm_loadu_pd(Bd + 4 * c + 2);
  const __m128d tol = _mm_set1_pd(kTolerance);
  const __m128d lo0 = _mm_sub_pd(_mm_loadu_pd(a.x_min.data()), tol), lo1 = _mm_sub_pd(_mm_loadu_pd(a.x_min.data() + 2), tol);
  const __m128d hi0 = _mm_add_pd(_mm_loadu_pd(a.x_max.data()), tol), hi1 = _mm_add_pd(_mm_loadu_pd(a.x_max.data() + 2), tol);
  __m128d x0 = _mm_loadu_pd(a.x0.data()), x1 = _mm_loadu_pd(a.x0.data() + 2);
  double* out = x.data();
  _mm_storeu_pd(out, x0);
  _mm_storeu_pd(out + 2, x1);
  for (int t = 0; t < T; ++t) {
    const __m128d s[4] = {_mm_unpacklo_pd(x0, x0), _mm_unpackhi_pd(x0, x0), _mm_unpacklo_pd(x1, x1),
                          _mm_unpackhi_pd(x1, x1)};
    const __m128d u0 = _mm_set1_pd(u[2 * t]), u1 = _mm_set1_pd(u[2 * t + 1]);
    __m128d n0 = _mm_mul_pd(A[0][0], s[0]), n1 = _mm_mul_pd(A[0][1], s[0]);
    for (int c = 1; c < 4; ++c) {
      n0 = _mm_add_pd(n0, _mm_mul_pd(A[c][0], s[c]));
      n1 = _mm_add_pd(n1, _mm_mul_pd(A[c][1], s[c]));
    }
    x0 = _mm_add_pd(n0, _mm_add_pd(_mm_mul_pd(B[0][0], u0), _mm_mul_pd(B[1][0], u1)));
    x1 = _mm_add_pd(n1, _mm_add_pd(_mm_mul_pd(B[0][1], u0), _mm_mul_pd(B[1][1], u1)));
    out += 4;
    _mm_storeu_pd(out, x0);
    _mm_storeu_pd(out + 2, x1);
    if (!check) continue;
    const __m128d outside = _mm_or_pd(_mm_or_pd(_mm_cmpgt_pd(x0, hi0), _mm_cmplt_pd(x0, lo0)),
                                      _mm_or_pd(_mm_cmpgt_pd(x1, hi1), _mm_cmplt_pd(x1, lo1)));
    if (_mm_movemask_pd(outside) != 0) return false;
  }
  return true;
}
#endif

bool roll_out_dynamic(const AgentModel& a, int T, const double* u, Matrix& x, bool check) {
  const int m = a.input_dim();
  x.col(0) = a.x0;
  for (int t = 0; t < T; ++t) {
    x.col(t + 1).noalias() = a.A * x.col(t);
    x.col(t + 1).noalias() += a.B * Eigen::Map<const Vector>(u + t * m, m);
    if (check && (((x.col(t + 1) - a.x_max).array() > kTolerance).any() ||
                  ((a.x_min - x.col(t + 1)).array() > kTolerance).any()))
      return false;
  }
  return true;
}

}  // namespace

// The states from x0 and the inputs of v_; with `check`, false when a state is out of its box
// (the states after it may then not be rolled out).
bool WorkingSetMaps::roll_out(const AgentBoxes& boxes, bool check) {
  const AgentModel& a = *boxes.agent;
  const int T = boxes.horizon, n = a.state_dim(), m = a.input_dim();
  x_.resize(n, T + 1);
  const double* u = v_.data();
  if (n == 4 && m == 2) {  // 2-D double integrator: the AVX2 + FMA kernel where there is one
    if (const auto kernel = kernels::active().roll_out_4x2) {
      double lo[4], hi[4];
      for (int k = 0; k < 4; ++k) lo[k] = a.x_min[k] - kTolerance, hi[k] = a.x_max[k] + kTolerance;
      return kernel(T, a.A.data(), a.B.data(), a.x0.data(), lo, hi, u, x_.data(), check);
    }
  }
#if defined(__SSE2__)
  if (n == 4 && m == 2) return roll_out_states_2d(a, T, u, x_, check);  // 2-D double integrator
#else
  if (n == 4 && m == 2) return roll_out_states<4, 2>(a, T, u, x_, check);
#endif
  if (n == 6 && m == 3) return roll_out_states<6, 3>(a, T, u, x_, check);  // 3-D
  if (n == 2 && m == 2) return roll_out_states<2, 2>(a, T, u, x_, check);  // single integrators
  if (n == 3 && m == 3) return roll_out_states<3, 3>(a, T, u, x_, check);
  return roll_out_dynamic(a, T, u, x_, check);
}

void WorkingSetMaps::evaluate(const Map& map, const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes) {
  map_value(map, s);
  roll_out(boxes, false);
}

bool WorkingSetMaps::certified(const Constraints& c, const AgentBoxes& boxes) {
  const Eigen::Index nV = qp_.Hinv->rows();
  for (size_t k = 0; k < c.sign.size(); ++k)
    if (c.sign[k] * v_[nV + static_cast<Eigen::Index>(k)] < -kTolerance) return false;
  const Vector &lb = *qp_.lb, &ub = *qp_.ub;
  // Vectorized (every answer of every agent passes here).
  if (!kernels::active().within(nV, v_.data(), input_lo_.data(), input_hi_.data())) return false;
  if (!roll_out(boxes, true)) return false;
  if (qp_.extra_rows() > 0 && !extra_rows_hold(true, c)) return false;
  // Complementarity: an active constraint holds with equality. It does by construction when S
  // is well conditioned; with nearly dependent constraints (multipliers ~1e12 at the largest
  // elastic weight) the solve with S can leave one slack while its multiplier acts.
  const int n = boxes.agent->state_dim();
  for (size_t k = 0; k < c.active.size(); ++k) {
    const int id = c.active[k];
    const bool lower = c.sign[k] >= 0;  // equalities (sign 0) have lb = ub
    if (id < nV) {
      if (std::abs(v_[id] - (lower ? lb[id] : ub[id])) > kTolerance) return false;
    } else if (id - nV >= qp_.box_rows()) {
      continue;  // extra_rows_hold checked it
    } else {
      const int r = id - static_cast<int>(nV), j = r % n, t = r / n + 1;
      const double b = lower ? boxes.agent->x_min[j] : boxes.agent->x_max[j];
      if (std::abs(x_(j, t) - b) > kTolerance) return false;
    }
  }
  return true;
}

// Every general row after Γ within its bounds at u = v_ (tolerance included), and with
// `complementary`, each active one at its bound.
bool WorkingSetMaps::extra_rows_hold(bool complementary, const Constraints& c) const {
  const Eigen::Index nV = qp_.Hinv->rows();
  const int first = qp_.box_rows(), rows = first + qp_.extra_rows();
  for (int r = first; r < rows; ++r) {
    const double value = constraint_dot(static_cast<int>(nV) + r, v_);
    if (value < (*qp_.lbA)[r] - kTolerance || value > (*qp_.ubA)[r] + kTolerance) return false;
  }
  if (!complementary) return true;
  for (size_t k = 0; k < c.active.size(); ++k) {
    const int id = c.active[k];
    if (id - nV < first) continue;
    const double bound = constraint_bound(id, c.sign[k] >= 0 ? -1 : 1);
    if (std::abs(constraint_dot(id, v_) - bound) > kTolerance) return false;
  }
  return true;
}

double WorkingSetMaps::answer_row_multiplier(int r) const {
  if (answered_ == nullptr) return 0.0;
  const Eigen::Index nV = qp_.Hinv->rows();
  for (size_t k = 0; k < answered_->active.size(); ++k)
    if (answered_->active[k] == static_cast<int>(nV) + r) return v_[nV + static_cast<Eigen::Index>(k)];
  return 0.0;
}

bool WorkingSetMaps::answer(const Map& map, const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes) {
  map_value(map, s);
  return certified(map, boxes);
}

void WorkingSetMaps::write(const AgentBoxes& boxes, Vector& u, Matrix& states, Matrix& inputs) {
  const Eigen::Index nV = qp_.Hinv->rows();
  u = v_.head(nV);
  if (states.rows() == x_.rows() && states.cols() == x_.cols())
    states.swap(x_);  // the rolled-out states change hands; x_ takes the old buffer as scratch
  else
    states = x_;
  inputs = u.reshaped(boxes.agent->input_dim(), boxes.horizon);
}

const WorkingSetKey* WorkingSetMaps::solve(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes, Vector& u,
                                           Matrix& states, Matrix& inputs) {
  answered_ = nullptr;
  for (size_t k = 0; k < maps_.size(); ++k) {
    if (!answer(maps_[k], s, boxes)) continue;
    write(boxes, u, states, inputs);
    std::rotate(maps_.begin(), maps_.begin() + static_cast<long>(k), maps_.begin() + static_cast<long>(k) + 1);
    answered_ = &maps_.front();
    return &maps_.front().key;
  }
  return nullptr;
}

const WorkingSetKey* WorkingSetMaps::predict(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes, int steps,
                                             bool dual, Vector& u, Matrix& states, Matrix& inputs) {
  if (maps_.empty()) return nullptr;
  const Matrix& HinvG = *qp_.HinvG;
  qs_ = *qp_.Hinv_gc;  // H⁻¹ g(s), shared by every working set the steps visit
  kernels::active().matvec(qs_.size(), HinvG.cols(), HinvG.data(), HinvG.rows(), s.data(), qs_.data(), true);
  evaluate(maps_.front(), s, boxes);  // v_, x_: the newest working set's solution at s
  load(maps_.front());
  current_key_ = maps_.front().key;
  if (const WorkingSetKey* key = active_set_steps(s, boxes, steps, u, states, inputs)) return key;
  // The steps can cycle or run out: the dual method cannot (each of its changes raises the
  // dual objective), and needs no more changes than the answer's working set differs by.
  if (!dual) return nullptr;
  const int changes = 4 * static_cast<int>(qp_.Hinv->rows());
  return dual_active_set(s, boxes, changes, u, states, inputs);
}

void WorkingSetMaps::make_dual_feasible() {
  const Eigen::Index nV = qp_.Hinv->rows();
  for (;;) {
    int worst = -1;
    double most = -kTolerance;
    for (size_t k = 0; k < work_.active.size(); ++k) {
      const double signed_lambda = work_.sign[k] * v_[nV + static_cast<Eigen::Index>(k)];
      if (signed_lambda < most) most = signed_lambda, worst = static_cast<int>(k);
    }
    if (worst < 0) return;
    current_key_[work_.active[worst]] = 0;
    leave(worst);
    work_value();
  }
}

int WorkingSetMaps::most_violated(const AgentBoxes& boxes, signed char& side) const {
  const Eigen::Index nV = qp_.Hinv->rows();
  const Vector &lb = *qp_.lb, &ub = *qp_.ub;
  const AgentModel& a = *boxes.agent;
  const int n = a.state_dim();
  int worst = -1;
  double gap = kTolerance;
  const auto consider = [&](int id, double value, double lo, double hi) {
    if (current_key_[id] != 0) return;
    if (lo - value > gap) gap = lo - value, worst = id, side = -1;
    if (value - hi > gap) gap = value - hi, worst = id, side = 1;
  };
  for (Eigen::Index i = 0; i < nV; ++i) consider(static_cast<int>(i), u_[i], lb[i], ub[i]);
  for (int t = 0; t < boxes.horizon; ++t)
    for (int j = 0; j < n; ++j) consider(static_cast<int>(nV) + t * n + j, x_(j, t + 1), a.x_min[j], a.x_max[j]);
  for (int r = qp_.box_rows(); r < static_cast<int>(qp_.Gamma->rows()); ++r) {
    const int id = static_cast<int>(nV) + r;
    consider(id, constraint_dot(id, u_), (*qp_.lbA)[r], (*qp_.ubA)[r]);
  }
  return worst;
}

// One change of the dual method: raise p's multiplier μ ≥ 0 (on the normal n_p = ±a_p that
// points into its feasible side) while u moves along the null space of the working set's normals
// (z = H⁻¹n_p − X r, r = S⁻¹ Aw H⁻¹n_p) and the active multipliers change by −μ r; stop where p
// holds (p joins) or where an active multiplier reaches zero first (it leaves, and p is tried
// again). Goldfarb & Idnani, Math. Programming 27 (1983), in the H⁻¹ form of our columns.
bool WorkingSetMaps::dual_step(int p, signed char side, int& changes, int max_changes) {
  const int nV = static_cast<int>(qp_.Hinv->rows());
  const double sigma = side < 0 ? 1.0 : -1.0;  // n_p = σ a_p, feasible side σ a_pᵀu ≥ σ b_p
  const double b = constraint_bound(p, side);
  const double* col_p = column(p);
  double mu = 0.0;
  while (changes++ < max_changes) {
    const int nw = static_cast<int>(work_.active.size());
    fill_gram_column(p);
    for (int k = 0; k < nw; ++k) r_[k] = sigma * gram_column_[k];
    factor_.solve_in_place(r_.data());
    z_ = sigma * Eigen::Map<const Vector>(col_p, nV);
    for (int k = 0; k < nw; ++k) z_ -= r_[k] * Eigen::Map<const Vector>(column(work_.active[k]), nV);
    double curvature = gram_column_[nw];  // n_pᵀz = a_pᵀH⁻¹a_p − σ Σ r_k a_kᵀH⁻¹a_p
    for (int k = 0; k < nw; ++k) curvature -= sigma * r_[k] * gram_column_[k];
    const double gap = sigma * (b - constraint_dot(p, u_));
    const bool joins_fully = curvature > 1e-12 * gram_column_[nw];
    const double full = joins_fully ? std::max(gap, 0.0) / curvature : std::numeric_limits<double>::infinity();
    double partial = std::numeric_limits<double>::infinity();
    int blocking = -1;
    for (int k = 0; k < nw; ++k) {
      if (work_.sign[k] == 0 || work_.sign[k] * r_[k] <= 0.0) continue;
      const double t = std::max(lam_[k] / r_[k], 0.0);
      if (t < partial) partial = t, blocking = k;
    }
    if (blocking < 0 && !joins_fully) return false;  // no step helps: the QP is infeasible
    const double t = std::min(full, partial);
    u_ += t * z_;
    for (int k = 0; k < nw; ++k) lam_[k] -= t * r_[k];
    mu += t;
    if (full <= partial) {
      if (!factor_.append(gram_column_.data(), kRelativePivot)) return false;
      push_active(p, side);
      lam_[nw] = sigma * mu;
      current_key_[p] = side;
      return true;
    }
    current_key_[work_.active[blocking]] = 0;
    leave(blocking);
    for (int k = blocking; k + 1 < nw; ++k) lam_[k] = lam_[k + 1];
  }
  return false;
}

const WorkingSetKey* WorkingSetMaps::dual_active_set(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes,
                                                     int iterations, Vector& u, Matrix& states, Matrix& inputs) {
  const Eigen::Index nV = qp_.Hinv->rows();
  load(maps_.front());
  current_key_ = maps_.front().key;
  work_value();
  make_dual_feasible();  // a working set whose solution's multipliers have the right signs
  u_ = v_.head(nV);
  for (size_t k = 0; k < work_.active.size(); ++k) lam_[k] = v_[nV + static_cast<Eigen::Index>(k)];
  int changes = 0;
  for (;;) {
    v_.head(nV) = u_;
    roll_out(boxes, false);
    signed char side = 0;
    const int p = most_violated(boxes, side);
    if (p < 0) break;
    if (!dual_step(p, side, changes, iterations)) return nullptr;
  }
  if (contains(current_key_)) return nullptr;  // a map that failed at s (rounding)
  work_value();  // the final working set's exact solution, free of the steps' rounding
  if (!certified(work_, boxes)) return nullptr;
  insert_work(current_key_, &s);
  write(boxes, u, states, inputs);
  answered_ = &maps_.front();
  return &maps_.front().key;
}

const WorkingSetKey* WorkingSetMaps::active_set_steps(const Eigen::Ref<const Vector>& s, const AgentBoxes& boxes,
                                                      int steps, Vector& u, Matrix& states, Matrix& inputs) {
  const Eigen::Index nV = qp_.Hinv->rows();
  const Vector &lb = *qp_.lb, &ub = *qp_.ub;
  const AgentModel& a = *boxes.agent;
  const int n = a.state_dim();
  for (int step = 0; step < steps; ++step) {
    next_key_ = current_key_;
    for (int k = static_cast<int>(work_.active.size()) - 1; k >= 0; --k)  // wrongly signed multipliers leave
      if (work_.sign[k] * v_[nV + k] < -kTolerance) {
        next_key_[work_.active[k]] = 0;
        leave(k);
      }
    // Violated constraints join; one that depends on those in (a velocity bound at two
    // consecutive steps and the input between them) stays out: the others imply it.
    for (Eigen::Index i = 0; i < nV; ++i) {
      if (current_key_[i] != 0) continue;
      const signed char side = v_[i] < lb[i] - kTolerance ? -1 : (v_[i] > ub[i] + kTolerance ? 1 : 0);
      if (side != 0 && join(static_cast<int>(i), side)) next_key_[i] = side;
    }
    for (int t = 0; t < boxes.horizon; ++t)
      for (int j = 0; j < n; ++j) {
        const Eigen::Index r = nV + static_cast<Eigen::Index>(t) * n + j;
        if (current_key_[r] != 0) continue;
        const double x = x_(j, t + 1);
        const signed char side = x < a.x_min[j] - kTolerance ? -1 : (x > a.x_max[j] + kTolerance ? 1 : 0);
        if (side != 0 && join(static_cast<int>(r), side)) next_key_[r] = side;
      }
    for (int r = qp_.box_rows(); r < static_cast<int>(qp_.Gamma->rows()); ++r) {
      const int id = static_cast<int>(nV) + r;
      if (current_key_[id] != 0) continue;
      const double value = constraint_dot(id, v_);
      const signed char side =
          value < (*qp_.lbA)[r] - kTolerance ? -1 : (value > (*qp_.ubA)[r] + kTolerance ? 1 : 0);
      if (side != 0 && join(id, side)) next_key_[id] = side;
    }
    // No new working set, or one whose map already failed at s: a cycle.
    if (next_key_ == current_key_ || contains(next_key_)) return nullptr;
    work_value();
    if (certified(work_, boxes)) {
      insert_work(next_key_, &s);
      write(boxes, u, states, inputs);
      answered_ = &maps_.front();
      return &maps_.front().key;
    }
    roll_out(boxes, false);  // the whole of x_, for the next step's joins
    current_key_.swap(next_key_);
  }
  return nullptr;
}

}  // namespace turboadmm::detail
