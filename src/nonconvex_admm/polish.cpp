#include "nonconvex_admm/polish.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "backends/admm/condensing.hpp"
#include "backends/admm/working_set_maps.hpp"

namespace turboadmm::detail {

namespace {

constexpr double kAtBound = 1e-8;      // a guess this close to a bound (relative to 1 + |bound|) holds it
constexpr double kFeasible = 1e-8;     // boxes' feasibility of the answer, absolute (m, m/s, m/s²)
constexpr double kRowFeasible = 1e-7;  // pair rows' feasibility, m (the pair distance's margin is ~3e-4)
constexpr double kSign = 1e-8;         // multiplier signs, relative to 1 + the largest multiplier
constexpr double kPivot = 1e-10;       // relative pivot below which a constraint depends on the others
constexpr int kRounds = 8;             // agents' active-set rounds of one polish (4 left crowds of 35+ unsettled)
constexpr double kStepRidge = 1e-7;    // relative ridge of the rows' dual solves (refined away)
constexpr int kRefinements = 3;        // iterative refinement of a ridged solve against K
constexpr int kReuseRefinements = 12;  // … with the last re-linearization's factorization
constexpr double kRefined = 1e-10;     // relative residual of a refined solve
constexpr int kDualSteps = 12;         // primal-dual active-set steps of the rows' dual
constexpr int kPrimalSteps = 60;       // the fallback's bound changes (each |B| + 1 solves), then give up
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr const char* kChanged = "working sets changed";  // attempt(): another round follows

// One agent's guessed working set as equalities Aw u = bw (condensed inputs u).
struct WorkingSet {
  Matrix Aw;
  Vector bw;
  std::vector<int> sign;   // +1: lower bound (needs ν ≥ 0), −1: upper (ν ≤ 0), 0: both bounds equal
  std::vector<int> index;  // each row's Candidate::index
};

bool at(double value, double bound) {
  return std::isfinite(bound) && std::abs(value - bound) <= kAtBound * (1.0 + std::abs(bound));
}

// Rows of a working set in `order`: each row a (1 × nV), its bound, its sign.
struct Candidate {
  Vector a;
  double b;
  int sign;
  int index;  // in the agent's key: input entry (t·m + k) or, past m·T, state row (t·n + k)
};

// The guessed working set's independent part (in the H⁻¹ metric).
WorkingSet independent_working_set(const std::vector<Candidate>& c, const Matrix& Hinv) {
  const int nV = static_cast<int>(Hinv.rows());
  Matrix A(static_cast<Eigen::Index>(c.size()), nV);
  for (size_t k = 0; k < c.size(); ++k) A.row(static_cast<Eigen::Index>(k)) = c[k].a.transpose();
  Matrix chol;
  std::vector<int> kept;
  independent_subset(A * Hinv * A.transpose(), kPivot, chol, kept);
  WorkingSet w;
  w.Aw.resize(static_cast<Eigen::Index>(kept.size()), nV);
  w.bw.resize(static_cast<Eigen::Index>(kept.size()));
  for (size_t q = 0; q < kept.size(); ++q) {
    w.Aw.row(static_cast<Eigen::Index>(q)) = c[kept[q]].a.transpose();
    w.bw[static_cast<Eigen::Index>(q)] = c[kept[q]].b;
    w.sign.push_back(c[kept[q]].sign);
    w.index.push_back(c[kept[q]].index);
  }
  return w;
}

// Pair row r's agent-side data: which agents, and the sign of each in nᵀ(p_i − p_j).
struct RowIncidence {
  int row;   // index into the active rows
  double s;  // +1 for the pair's i, −1 for its j
};

// λ on the free rows (state 0) with the others at their bounds (−1: 0, +1: μ): K_FF λ_F = b_F − K_F,μ μ.
// Factored with a ridge (K is singular where rows depend on each other: more contacts than the
// agents' free directions), then refined against K itself: the ridge picks one of the
// equivalent answers and costs no accuracy in the rows' gaps.
//
// The factor is of the whole K + ridge, kept in `cache` across the dual's steps and the polish's
// re-linearizations: the free rows' system is its bordered form (a Schur complement on the few
// bound rows B: x = z − W S⁻¹ z_B with z = (K + ridge)⁻¹ r, W = (K + ridge)⁻¹ E_B, S = W_B), so a
// step that moves a few rows between free and bound costs |B| + 1 triangular solves instead of a
// factorization. A factor of an earlier K (the last re-linearization's, a little off)
// preconditions the refinement and is refactored when the refinement does not converge.
class FreeRows {
 public:
  FreeRows(const Matrix& K, double ridge, const std::vector<signed char>& state, PolishFactor& cache)
      : K_(K), ridge_(ridge), cache_(cache), R_(K.rows()) {
    for (Eigen::Index r = 0; r < R_; ++r) (state[r] == 0 ? free_ : bound_).push_back(r);
  }
  Eigen::Index free_count() const { return static_cast<Eigen::Index>(free_.size()); }
  const std::vector<Eigen::Index>& free_rows() const { return free_; }

  // x_F with K_FF x_F = r_F (r: length R, read on the free rows only; x: length R, 0 on B);
  // false on a failed factor.
  bool solve(const Vector& r, Vector& x) {
    if (cache_.size != R_ && !factor()) return false;
    if (!border()) return false;
    const Vector rf = restricted(r);
    const double scale = 1.0 + rf.cwiseAbs().maxCoeff();
    const bool reuse = !cache_.fresh;
    const bool refined = refine(rf, x, reuse ? kReuseRefinements : kRefinements, kRefined * scale, reuse);
    if (reuse && !refined) {  // too far off: refactor
      if (!factor() || !border()) return false;
      refine(rf, x, kRefinements, kRefined * scale, false);
    }
    return x.allFinite();
  }

 private:
  // x = the bordered solve of rf, then up to `steps` refinements against K_FF, until the residual
  // is within `tolerance`; returns whether it got there. `contracting`: give up as soon as a step
  // does not cut the residual tenfold (a stale factor that far off costs less refactored).
  bool refine(const Vector& rf, Vector& x, int steps, double tolerance, bool contracting) const {
    apply(rf, x);
    double last = kInfinity;
    for (int k = 0; k <= steps; ++k) {
      const Vector residual = rf - product(x);
      const double size = residual.cwiseAbs().maxCoeff();
      if (size <= tolerance) return true;
      if (k == steps || (contracting && size > 0.1 * last)) return false;
      last = size;
      Vector dx;
      apply(residual, dx);
      x += dx;
    }
    return false;
  }
  bool factor() {
    Matrix H = K_;
    H.diagonal().array() += ridge_;
    cache_.llt.compute(H);
    cache_.size = R_;
    cache_.fresh = true;
    cache_.have_column.assign(static_cast<size_t>(R_), 0);
    bordered_ = false;
    return cache_.llt.info() == Eigen::Success;
  }
  // W and S's factor for the bound rows (once per factor and row split). W's columns, the
  // factor's inverse columns, are kept in the cache: a dual step moves only a few rows.
  bool border() {
    if (bordered_) return true;
    bordered_ = true;
    const Eigen::Index nb = static_cast<Eigen::Index>(bound_.size());
    if (nb == 0) return true;
    if (cache_.inverse_columns.rows() != R_) {
      cache_.inverse_columns.resize(R_, R_);
      cache_.have_column.assign(static_cast<size_t>(R_), 0);
    }
    W_.resize(R_, nb);
    for (Eigen::Index k = 0; k < nb; ++k) {
      const Eigen::Index row = bound_[k];
      if (!cache_.have_column[row]) {
        auto column = cache_.inverse_columns.col(row);
        column.setZero();
        column[row] = 1.0;
        cache_.llt.solveInPlace(column);
        cache_.have_column[row] = 1;
      }
      W_.col(k) = cache_.inverse_columns.col(row);
    }
    Matrix S(nb, nb);
    for (Eigen::Index k = 0; k < nb; ++k) S.row(k) = W_.row(bound_[k]);
    S_.compute(S);
    return S_.info() == Eigen::Success;
  }
  // The full-length vector with r on the free rows, 0 on the bound ones, and back.
  Vector restricted(const Vector& r) const {
    Vector out = Vector::Zero(R_);
    for (Eigen::Index f : free_) out[f] = r[f];
    return out;
  }
  // x (full length, 0 on B) = (K + ridge)_FF⁻¹ r_F by the bordered solve.
  void apply(const Vector& r, Vector& x) const {
    x = cache_.llt.solve(r);
    if (!bound_.empty()) {
      Vector zb(static_cast<Eigen::Index>(bound_.size()));
      for (size_t k = 0; k < bound_.size(); ++k) zb[static_cast<Eigen::Index>(k)] = x[bound_[k]];
      x.noalias() -= W_ * S_.solve(zb);
      for (Eigen::Index b : bound_) x[b] = 0.0;  // exactly: rounding leaves ~1e-16
    }
  }
  // K_FF x_F as a full-length vector (0 on B); x is 0 on B.
  Vector product(const Vector& x) const {
    Vector y = K_ * x;
    for (Eigen::Index b : bound_) y[b] = 0.0;
    return y;
  }

  const Matrix& K_;
  double ridge_;
  PolishFactor& cache_;
  Eigen::Index R_;
  std::vector<Eigen::Index> free_, bound_;
  bool bordered_ = false;
  Matrix W_;
  Eigen::LLT<Matrix> S_;
};

bool solve_free(const Matrix& K, double ridge, const Vector& b, const std::vector<signed char>& state, double mu,
                Vector& lambda, PolishFactor& cache) {
  const Eigen::Index R = K.rows();
  Vector rhs = b;  // b_F − K_F,μ μ: the rows at λ = μ move to the right-hand side
  for (Eigen::Index r = 0; r < R; ++r) {
    if (state[r] == 0) continue;
    lambda[r] = state[r] < 0 ? 0.0 : mu;
    if (state[r] > 0) rhs -= K.col(r) * mu;
  }
  FreeRows rows(K, ridge, state, cache);
  if (rows.free_count() == 0) return true;
  Vector x;
  if (!rows.solve(rhs, x)) return false;
  for (Eigen::Index f : rows.free_rows()) lambda[f] = x[f];
  return lambda.allFinite();
}

// The fallback where the primal-dual steps cycle: monotone primal active-set steps (one bound
// change per step, the objective falls at each) from the feasible point clip(λ, 0, μ); at most
// kPrimalSteps of them (a polish is only worth a few).
bool primal_active_set(const Matrix& K, double ridge, const Vector& b, double mu, double tol,
                       std::vector<signed char>& state, Vector& lambda, PolishFactor& cache) {
  const int R = static_cast<int>(K.rows());
  for (int r = 0; r < R; ++r) {
    lambda[r] = std::clamp(lambda[r], 0.0, mu);
    state[r] = lambda[r] <= 0.0 ? -1 : (lambda[r] >= mu ? 1 : 0);
  }
  Vector target = lambda;
  for (int step = 0; step < kPrimalSteps; ++step) {
    target = lambda;
    if (!solve_free(K, ridge, b, state, mu, target, cache)) return false;
    double alpha = 1.0;
    int blocking = -1;
    for (int r = 0; r < R; ++r) {
      if (state[r] != 0) continue;
      if (target[r] < 0.0 && lambda[r] - target[r] > 0.0 && lambda[r] / (lambda[r] - target[r]) < alpha)
        alpha = lambda[r] / (lambda[r] - target[r]), blocking = r;
      if (target[r] > mu && target[r] - lambda[r] > 0.0 && (mu - lambda[r]) / (target[r] - lambda[r]) < alpha)
        alpha = (mu - lambda[r]) / (target[r] - lambda[r]), blocking = r;
    }
    for (int r = 0; r < R; ++r)
      if (state[r] == 0) lambda[r] += alpha * (target[r] - lambda[r]);
    if (blocking >= 0) {
      state[blocking] = target[blocking] < 0.0 ? -1 : 1;
      lambda[blocking] = state[blocking] < 0 ? 0.0 : mu;
      continue;
    }
    const Vector gradient = K * lambda - b;  // at the free rows' optimum: free the worst bound
    int worst = -1;
    double violation = tol;
    for (int r = 0; r < R; ++r) {
      const double v = state[r] < 0 ? -gradient[r] : (state[r] > 0 ? gradient[r] : 0.0);
      if (v > violation) violation = v, worst = r;
    }
    if (worst < 0) return true;
    state[worst] = 0;
  }
  return false;
}

}  // namespace

// λ = argmin ½λᵀKλ − bᵀλ over 0 ≤ λ ≤ μ by primal-dual active-set steps on the bounds
// (Hintermüller, Ito & Kunisch 2002), from `state` (the last polish's; rows beyond it free): each
// step solves for the free rows with the others at their bounds, frees a bounded row whose
// gradient points inside, and bounds a free row that left [0, μ]. Where they cycle (rows that
// depend on each other), monotone primal steps take over.
bool rows_dual(const Matrix& K, const Vector& b, double mu, Vector& lambda, PolishWarmStart& warm) {
  std::vector<signed char>& state = warm.dual_state;
  const int R = static_cast<int>(K.rows());
  const double ridge = kStepRidge * std::max(1.0, K.diagonal().maxCoeff());
  state.resize(static_cast<size_t>(R), 0);  // 0 free, −1 at 0, +1 at μ: the caller's last, new rows free
  lambda = Vector::Zero(R);
  warm.factor.fresh = false;  // of an earlier K, if any
  const double tol = kSign * (1.0 + b.cwiseAbs().maxCoeff());
  for (int step = 0; step < kDualSteps; ++step) {
    if (!solve_free(K, ridge, b, state, mu, lambda, warm.factor)) return false;
    const Vector gradient = K * lambda - b;
    bool changed = false;
    for (int r = 0; r < R; ++r) {
      signed char next = state[r];
      if (state[r] == 0 && lambda[r] < 0.0) next = -1;
      if (state[r] == 0 && lambda[r] > mu) next = 1;
      if (state[r] < 0 && gradient[r] < -tol) next = 0;
      if (state[r] > 0 && gradient[r] > tol) next = 0;
      changed = changed || next != state[r];
      state[r] = next;
    }
    if (!changed) return true;
  }
  return primal_active_set(K, ridge, b, mu, tol, state, lambda, warm.factor);
}


ActiveSetPolish::ActiveSetPolish(const Problem& problem) : problem_(&problem) {
  const int T = problem.horizon;
  agents_.reserve(problem.agents.size());
  for (const AgentModel& a : problem.agents) {
    const int n = a.state_dim(), m = a.input_dim(), dp = a.position_dim();
    CondensedAgent c;
    condense_dynamics(a, T, c.Gamma, c.phi);
    Matrix H = Matrix::Zero(m * T, m * T);
    c.g = Vector::Zero(m * T);
    for (int t = 0; t < T; ++t) {
      const Matrix& Q = t + 1 == T ? a.Q_T : a.Q;
      const int k = (t + 1) * m;  // x_t+1 depends on u_0..u_t only: Γ's other columns are zero there
      const auto G_t = c.Gamma.block(t * n, 0, n, k);
      const Matrix QG = Q * G_t;
      H.topLeftCorner(k, k).noalias() += G_t.transpose() * QG;
      c.g.head(k).noalias() += G_t.transpose() * (Q * (c.phi.segment(t * n, n) - a.reference.col(t + 1)));
      H.block(t * m, t * m, m, m) += a.R;
    }
    c.Hinv = H.llt().solve(Matrix::Identity(m * T, m * T));
    c.Chat.resize(dp * T, m * T);
    c.p_free.resize(dp * T);
    for (int t = 0; t < T; ++t) {
      c.Chat.middleRows(t * dp, dp) = a.C * c.Gamma.middleRows(t * n, n);
      c.p_free.segment(t * dp, dp) = a.C * c.phi.segment(t * n, n);
    }
    agents_.push_back(std::move(c));
  }
}

// An agent's working set as a key: per input entry then per state row, −1 at its lower bound,
// +1 at its upper, 0 free.
using Key = std::vector<signed char>;

PolishResult ActiveSetPolish::solve(const Linearization& lin, double margin, const std::vector<PairRow>& rows,
                                    std::vector<PairRow>& active, const Trajectory& guess,
                                    PolishWarmStart& warm) const {
  const Problem& p = *problem_;
  const int N = p.num_agents(), T = p.horizon;
  std::vector<Key> keys(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) {
    const AgentModel& a = p.agents[i];
    const int n = a.state_dim(), m = a.input_dim();
    Key& key = keys[i];
    key.assign(static_cast<size_t>((m + n) * T), 0);
    for (int t = 0; t < T; ++t) {
      for (int k = 0; k < m; ++k) {
        const double u = guess.inputs[i](k, t);
        key[t * m + k] = at(u, a.u_min[k]) ? -1 : (at(u, a.u_max[k]) ? 1 : 0);
      }
      for (int k = 0; k < n; ++k) {
        const double x = guess.states[i](k, t + 1);
        key[m * T + t * n + k] = at(x, a.x_min[k]) ? -1 : (at(x, a.x_max[k]) ? 1 : 0);
      }
    }
  }
  PolishResult out;
  // Primal-dual active-set rounds (Hintermüller, Ito & Kunisch 2002) from ADMM's guess:
  // wrongly signed agent constraints leave, violated boxes and pair rows join.
  for (int round = 0; round < kRounds; ++round) {
    out = attempt(lin, margin, rows, active, keys, warm);
    if (out.accepted || out.reason != kChanged) return out;  // the same pointer: another round
  }
  out.reason = "the working sets did not settle";
  return out;
}

PolishResult ActiveSetPolish::attempt(const Linearization& lin, double margin, const std::vector<PairRow>& rows,
                                      std::vector<PairRow>& active, std::vector<Key>& keys,
                                      PolishWarmStart& warm) const {
  const Problem& p = *problem_;
  const int N = p.num_agents(), T = p.horizon, R = static_cast<int>(active.size());
  PolishResult out;
  // Each agent's rows among the active ones.
  std::vector<std::vector<RowIncidence>> incidence(static_cast<size_t>(N));
  for (int r = 0; r < R; ++r) {
    const AgentPair& pair = p.pairs[active[r].pair];
    incidence[pair.i].push_back({r, 1.0});
    incidence[pair.j].push_back({r, -1.0});
  }
  // Per agent: its working set, the projected inverse on its rows, its solution without forces.
  struct AgentSystem {
    WorkingSet ws;
    Matrix X;                 // H⁻¹Awᵀ
    Eigen::LLT<Matrix> S;     // Aw X
    Matrix E;                 // one row per incident pair row: s·nᵀĈ_t
    Matrix ZEt;               // Z Eᵀ
    Vector u0;                // the solution without pair forces
  };
  std::vector<AgentSystem> sys(static_cast<size_t>(N));
  Matrix K = Matrix::Zero(R, R);
  Vector b(R);
  for (int r = 0; r < R; ++r) b[r] = p.pair_distance(p.pairs[active[r].pair]) + margin;
  for (int i = 0; i < N; ++i) {
    const AgentModel& a = p.agents[i];
    const CondensedAgent& c = agents_[i];
    const int n = a.state_dim(), m = a.input_dim(), dp = a.position_dim(), nV = m * T;
    std::vector<Candidate> candidates;
    const Key& key = keys[i];
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < m; ++k) {
        const int idx = t * m + k;
        if (key[idx] == 0) continue;
        const double lo = a.u_min[k], hi = a.u_max[k];
        candidates.push_back({Vector::Unit(nV, idx), key[idx] < 0 ? lo : hi, lo == hi ? 0 : -key[idx], idx});
      }
    for (int t = 0; t < T; ++t)  // state rows: Γ_r u = x − φ_r
      for (int k = 0; k < n; ++k) {
        const int r = t * n + k, idx = nV + r;
        if (key[idx] == 0) continue;
        const double lo = a.x_min[k], hi = a.x_max[k];
        candidates.push_back({c.Gamma.row(r).transpose(), (key[idx] < 0 ? lo : hi) - c.phi[r], lo == hi ? 0 : -key[idx], idx});
      }
    AgentSystem& s = sys[i];
    s.ws = independent_working_set(candidates, c.Hinv);
    const Eigen::Index nw = s.ws.Aw.rows();
    s.X = c.Hinv * s.ws.Aw.transpose();
    const Vector q0 = c.Hinv * c.g;
    if (nw > 0) {
      s.S.compute(s.ws.Aw * s.X);
      if (s.S.info() != Eigen::Success) {
        out.reason = "dependent agent constraints";
        return out;
      }
      s.u0 = s.X * s.S.solve(s.ws.bw + s.ws.Aw * q0) - q0;
    } else {
      s.u0 = -q0;
    }
    const auto& rows_i = incidence[i];
    const Eigen::Index q = static_cast<Eigen::Index>(rows_i.size());
    if (q == 0) continue;
    s.E.resize(q, nV);
    for (Eigen::Index k = 0; k < q; ++k) {
      const PairRow& row = active[rows_i[k].row];
      const auto normal = lin.normals[row.pair].col(row.step - 1);
      s.E.row(k) = rows_i[k].s * normal.transpose() * c.Chat.middleRows((row.step - 1) * dp, dp);
      b[rows_i[k].row] -= rows_i[k].s * normal.dot(c.p_free.segment((row.step - 1) * dp, dp)) + s.E.row(k).dot(s.u0);
    }
    s.ZEt = c.Hinv * s.E.transpose();
    if (nw > 0) s.ZEt -= s.X * s.S.solve(s.ws.Aw * s.ZEt);
    const Matrix Ki = s.E * s.ZEt;
    for (Eigen::Index k = 0; k < q; ++k)
      for (Eigen::Index l = 0; l < q; ++l) K(rows_i[k].row, rows_i[l].row) += Ki(k, l);
  }
  // The rows' multipliers from the dual of the agents' equality-constrained QPs: minimize
  // ½λᵀKλ − bᵀλ over 0 ≤ λ (≤ μ for elastic rows), whose gradient Kλ − b is each row's gap
  // beyond d. Rows the guess holds but that do not act end at λ = 0 with a gap ≥ 0; rows that
  // depend on the others (more contacts than the agents' free directions) share their λ
  // (K is then singular: a tiny ridge picks one of the equivalent answers).
  Vector lambda = Vector::Zero(R);
  if (R > 0 && !rows_dual(K, b, lin.is_elastic() ? lin.elastic_weight : kInfinity, lambda, warm)) {
    out.reason = "the rows' dual QP failed";
    return out;
  }
  const double largest = R > 0 ? lambda.cwiseAbs().maxCoeff() : 0.0;
  const double sign_tol = kSign * (1.0 + largest);
  if (R > 0 && lambda.minCoeff() < -sign_tol) {
    out.reason = "a pair row pulls";
    return out;
  }
  if (lin.is_elastic() && largest > lin.elastic_weight + sign_tol) {
    out.reason = "a pair row beyond the elastic weight";
    return out;
  }
  // Each agent's answer, its multipliers' signs and its boxes: wrongly signed constraints
  // leave the key, violated boxes join it.
  bool changed = false;
  Trajectory traj;
  traj.states.resize(static_cast<size_t>(N));
  traj.inputs.resize(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) {
    const AgentModel& a = p.agents[i];
    const CondensedAgent& c = agents_[i];
    const AgentSystem& s = sys[i];
    const int n = a.state_dim(), m = a.input_dim();
    Key& key = keys[i];
    const auto& rows_i = incidence[i];
    Vector lam_i(static_cast<Eigen::Index>(rows_i.size()));
    for (size_t k = 0; k < rows_i.size(); ++k) lam_i[static_cast<Eigen::Index>(k)] = lambda[rows_i[k].row];
    Vector u = s.u0;
    if (lam_i.size() > 0) u.noalias() += s.ZEt * lam_i;
    if (s.ws.Aw.rows() > 0) {
      Vector gp = c.g;
      if (lam_i.size() > 0) gp.noalias() -= s.E.transpose() * lam_i;
      const Vector nu = s.S.solve(s.ws.bw + s.ws.Aw * (c.Hinv * gp));
      const double nu_tol = kSign * (1.0 + nu.cwiseAbs().maxCoeff());
      for (Eigen::Index k = 0; k < nu.size(); ++k)
        if (s.ws.sign[k] * nu[k] < -nu_tol) key[s.ws.index[k]] = 0, changed = true;
    }
    Matrix& x = traj.states[i];
    Matrix& us = traj.inputs[i];
    us = u.reshaped(m, T);
    x.resize(n, T + 1);
    x.col(0) = a.x0;
    for (int t = 0; t < T; ++t) {
      x.col(t + 1).noalias() = a.A * x.col(t) + a.B * us.col(t);
      for (int k = 0; k < m; ++k) {
        signed char& e = key[t * m + k];
        if (e == 0 && us(k, t) < a.u_min[k] - kFeasible) e = -1, changed = true;
        if (e == 0 && us(k, t) > a.u_max[k] + kFeasible) e = 1, changed = true;
      }
      for (int k = 0; k < n; ++k) {
        signed char& e = key[m * T + t * n + k];
        if (e == 0 && x(k, t + 1) < a.x_min[k] - kFeasible) e = -1, changed = true;
        if (e == 0 && x(k, t + 1) > a.x_max[k] + kFeasible) e = 1, changed = true;
      }
    }
  }
  for (const PairRow& row : rows) {
    const AgentPair& pair = p.pairs[row.pair];
    const AgentModel &ai = p.agents[pair.i], &aj = p.agents[pair.j];
    const double gap = lin.normals[row.pair].col(row.step - 1).dot(ai.C * traj.states[pair.i].col(row.step) -
                                                                  aj.C * traj.states[pair.j].col(row.step));
    if (gap >= p.pair_distance(pair) + margin - kRowFeasible) continue;
    if (std::find(active.begin(), active.end(), row) != active.end()) {
      out.reason = "a pair row is violated";  // held, yet violated: the rows' dual QP is off
      return out;
    }
    active.push_back(row), changed = true;
  }
  if (changed) {
    out.reason = kChanged;
    return out;
  }
  out.multipliers.assign(p.pairs.size(), Vector::Zero(T));
  for (int r = 0; r < R; ++r) out.multipliers[active[r].pair][active[r].step - 1] = std::max(0.0, lambda[r]);
  out.trajectory = std::move(traj);
  out.accepted = true;
  return out;
}

}  // namespace turboadmm::detail
