#include "turboadmm/backends/centralized/hpipm_backend.hpp"

#include <hpipm_d_ocp_qp.h>
#include <hpipm_d_ocp_qp_dim.h>
#include <hpipm_d_ocp_qp_ipm.h>
#include <hpipm_d_ocp_qp_sol.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "backends/centralized/centralized_backend.hpp"
#include "common/stopwatch.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

// A one-sided row or box gets mask 0 on its infinite side (HPIPM then keeps that multiplier at
// zero and leaves the side out of residuals and complementarity) and a placeholder value that
// is never read. A large finite bound instead (ug = 1e30, mask 1) does not work: such sides
// have slacks ~1e30, HPIPM's complementarity residual stalls at ~1e14, and every mode ends in
// MAX_ITER or MIN_STEP from crossing-4 on (measured). With the mask the placeholder does not
// matter (0 and 1e30 gave identical iterates).
constexpr double kMasked = 0.0;
constexpr double kMaskOff = 0.0;

// HPIPM's enum hpipm_status (hpipm_common.h).
Status map_status(int status) {
  switch (status) {
    case SUCCESS: return Status::Solved;
    case MAX_ITER: return Status::MaxIterations;
    case INCONS_EQ: return Status::PrimalInfeasible;
    case MIN_STEP:  // step length below alpha_min: stalled, not converged
    case NAN_SOL:
    default: return Status::NumericalFailure;
  }
}

const char* status_name(int status) {
  switch (status) {
    case SUCCESS: return "SUCCESS";
    case MAX_ITER: return "MAX_ITER";
    case MIN_STEP: return "MIN_STEP";
    case NAN_SOL: return "NAN_SOL";
    case INCONS_EQ: return "INCONS_EQ";
  }
  return "UNKNOWN";
}

hpipm_mode to_hpipm(HpipmMode mode) {
  switch (mode) {
    case HpipmMode::SpeedAbs: return SPEED_ABS;
    case HpipmMode::Speed: return SPEED;
    case HpipmMode::Balance: return BALANCE;
    case HpipmMode::Robust: return ROBUST;
  }
  return BALANCE;
}

// Memory owned for HPIPM's create() calls (they align internally to 64 bytes).
struct Buffer {
  std::vector<char> bytes;
  void* reserve(hpipm_size_t size) {
    bytes.assign(size, 0);
    return bytes.data();
  }
};

// The entries of a stacked x_t or u_t that have a finite bound (HPIPM's idxbx / idxbu), and
// the values and masks HPIPM gets for them.
struct Box {
  std::vector<int> index;
  std::vector<double> lower, upper, lower_mask, upper_mask;

  void add(int k, double lo, double hi) {
    if (!std::isfinite(lo) && !std::isfinite(hi)) return;
    index.push_back(k);
    lower.push_back(std::isfinite(lo) ? lo : -kMasked);
    upper.push_back(std::isfinite(hi) ? hi : kMasked);
    lower_mask.push_back(std::isfinite(lo) ? 1.0 : kMaskOff);
    upper_mask.push_back(std::isfinite(hi) ? 1.0 : kMaskOff);
  }
  int size() const { return static_cast<int>(index.size()); }
};

double* ptr(std::vector<double>& v) {
  static double dummy = 0.0;
  return v.empty() ? &dummy : v.data();
}
int* ptr(std::vector<int>& v) {
  static int dummy = 0;
  return v.empty() ? &dummy : v.data();
}
double* ptr(Matrix& m) {
  static double dummy = 0.0;
  return m.size() == 0 ? &dummy : m.data();
}
double* ptr(Vector& v) {
  static double dummy = 0.0;
  return v.size() == 0 ? &dummy : v.data();
}

}  // namespace

const char* to_string(HpipmMode mode) {
  switch (mode) {
    case HpipmMode::SpeedAbs: return "speed_abs";
    case HpipmMode::Speed: return "speed";
    case HpipmMode::Balance: return "balance";
    case HpipmMode::Robust: return "robust";
  }
  return "unknown";
}

HpipmMode hpipm_mode_from_string(const std::string& name) {
  for (HpipmMode m : {HpipmMode::SpeedAbs, HpipmMode::Speed, HpipmMode::Balance, HpipmMode::Robust})
    if (name == to_string(m)) return m;
  throw InvalidInputError("hpipm.mode", "unknown mode '" + name + "' (known: speed_abs, speed, balance, robust)");
}

void HpipmSettings::validate() const {
  if (mode != HpipmMode::SpeedAbs && mode != HpipmMode::Speed && mode != HpipmMode::Balance &&
      mode != HpipmMode::Robust)
    throw InvalidInputError("hpipm.mode", "not a HpipmMode value");
  if (max_iterations < 1) throw InvalidInputError("hpipm.max_iterations", "must be >= 1");
  if (!(mu0 > 0.0) || !std::isfinite(mu0)) throw InvalidInputError("hpipm.mu0", "must be finite and > 0");
  const std::pair<const char*, double> tolerances[] = {
      {"hpipm.tol_stat", tol_stat}, {"hpipm.tol_eq", tol_eq}, {"hpipm.tol_ineq", tol_ineq}, {"hpipm.tol_comp", tol_comp}};
  for (const auto& [field, value] : tolerances)
    if (!(value > 0.0) || !std::isfinite(value)) throw InvalidInputError(field, "must be finite and > 0");
}

struct HpipmBackend::Impl {
  const Problem* problem = nullptr;
  std::unique_ptr<CentralizedQpBuilder> builder;
  bool eliminate_x0 = false;
  bool elastic = false;  // pair rows soft (HPIPM's native slacks), see build()
  int revision = 0;      // of the builder's structure this was built for
  int T = 0, NX = 0, NU = 0, num_pairs = 0;
  std::vector<int> x_offset, u_offset;  // agent's block in the stacked x_t / u_t
  std::vector<int> nx, nu, nbx, nbu, ng, ns;
  std::vector<Box> xbox, ubox;  // per stage
  // Per stage t, its obstacle rows (agent, k: the agent's obstacle row k), after the pair rows
  // among the stage's general constraints.
  struct ObstacleRef {
    int agent, row;
  };
  std::vector<std::vector<ObstacleRef>> obstacles_at;
  Matrix C;                 // ng[t] × NX, the general rows of one stage (scratch: set_C copies)
  std::vector<double> lg;   // ng[t], likewise

  Buffer dim_mem, qp_mem, sol_mem, arg_mem, ws_mem;
  d_ocp_qp_dim dim{};
  d_ocp_qp qp{};
  d_ocp_qp_sol sol{};
  d_ocp_qp_ipm_arg arg{};
  d_ocp_qp_ipm_ws ws{};
  bool ready = false;

  void build(const Problem& p, const HpipmSettings& s, bool elastic_rows);
  void set_elastic_weight(double weight);
  void set_general_rows(const Linearization& lin);
};

void HpipmBackend::Impl::build(const Problem& p, const HpipmSettings& s, bool elastic_rows) {
  problem = &p;
  eliminate_x0 = s.eliminate_initial_state;
  elastic = elastic_rows;
  T = p.horizon;
  num_pairs = static_cast<int>(p.pairs.size());
  const int N = p.num_agents();
  x_offset.assign(N, 0);
  u_offset.assign(N, 0);
  NX = NU = 0;
  for (int i = 0; i < N; ++i) {
    x_offset[i] = NX;
    u_offset[i] = NU;
    NX += p.agents[i].state_dim();
    NU += p.agents[i].input_dim();
  }

  // Stacked data of one stage.
  Matrix A = Matrix::Zero(NX, NX), B = Matrix::Zero(NX, NU), Q = Matrix::Zero(NX, NX), QT = Matrix::Zero(NX, NX),
         R = Matrix::Zero(NU, NU);
  Vector x0(NX), xlo(NX), xhi(NX), ulo(NU), uhi(NU);
  for (int i = 0; i < N; ++i) {
    const auto& a = p.agents[i];
    const int n = a.state_dim(), m = a.input_dim(), ox = x_offset[i], ou = u_offset[i];
    A.block(ox, ox, n, n) = a.A;
    B.block(ox, ou, n, m) = a.B;
    Q.block(ox, ox, n, n) = a.Q;
    QT.block(ox, ox, n, n) = a.Q_T;
    R.block(ou, ou, m, m) = a.R;
    x0.segment(ox, n) = a.x0;
    xlo.segment(ox, n) = a.x_min;
    xhi.segment(ox, n) = a.x_max;
    ulo.segment(ou, m) = a.u_min;
    uhi.segment(ou, m) = a.u_max;
  }

  nx.assign(T + 1, NX);
  nu.assign(T + 1, NU);
  nu[T] = 0;
  if (eliminate_x0) nx[0] = 0;
  xbox.assign(T + 1, Box{});
  ubox.assign(T + 1, Box{});
  if (!eliminate_x0)
    for (int k = 0; k < NX; ++k) xbox[0].add(k, x0(k), x0(k));
  for (int t = 1; t <= T; ++t)
    for (int k = 0; k < NX; ++k) xbox[t].add(k, xlo(k), xhi(k));
  for (int t = 0; t < T; ++t)
    for (int k = 0; k < NU; ++k) ubox[t].add(k, ulo(k), uhi(k));
  nbx.resize(T + 1);
  nbu.resize(T + 1);
  // Obstacle rows are stage-local on x_t: general rows of stage t, never soft (idxs below covers
  // the pair rows only; centralized_qp.hpp says why).
  obstacles_at.assign(T + 1, {});
  const std::vector<ObstacleRows>& plan = builder->obstacle_plan();
  for (std::size_t i = 0; i < plan.size(); ++i)
    for (int k = 0; k < plan[i].size(); ++k) obstacles_at[plan[i].step[k]].push_back({static_cast<int>(i), k});
  ng.assign(T + 1, 0);
  for (int t = 1; t <= T; ++t) ng[t] = num_pairs + static_cast<int>(obstacles_at[t].size());
  ns.assign(T + 1, elastic ? num_pairs : 0);
  ns[0] = 0;
  for (int t = 0; t <= T; ++t) {
    nbx[t] = xbox[t].size();
    nbu[t] = ubox[t].size();
  }

  d_ocp_qp_dim_create(T, &dim, dim_mem.reserve(d_ocp_qp_dim_memsize(T)));
  d_ocp_qp_dim_set_all(nx.data(), nu.data(), nbx.data(), nbu.data(), ng.data(), ns.data(), &dim);
  d_ocp_qp_create(&dim, &qp, qp_mem.reserve(d_ocp_qp_memsize(&dim)));
  d_ocp_qp_sol_create(&dim, &sol, sol_mem.reserve(d_ocp_qp_sol_memsize(&dim)));

  // Dynamics x_t+1 = A x_t + B u_t + b_t (b_0 = A x0 when x_0 is eliminated).
  for (int t = 0; t < T; ++t) {
    Matrix At = (t == 0 && eliminate_x0) ? Matrix(NX, 0) : A;
    Vector bt = (t == 0 && eliminate_x0) ? Vector(A * x0) : Vector::Zero(NX);
    d_ocp_qp_set_A(t, ptr(At), &qp);
    d_ocp_qp_set_B(t, B.data(), &qp);
    d_ocp_qp_set_b(t, bt.data(), &qp);
  }
  // Cost ½xᵀQx + qᵀx + ½uᵀRu, q = −Q r (constants dropped: the objective is recomputed on the
  // centralized QP). Stage 0's state term is a constant (x_0 fixed).
  for (int t = 0; t <= T; ++t) {
    const Matrix& W = (t == T) ? QT : Q;
    Vector q(NX);
    for (int i = 0; i < N; ++i) {
      const auto& a = p.agents[i];
      const Matrix& Wi = (t == T) ? a.Q_T : a.Q;
      q.segment(x_offset[i], a.state_dim()) = -Wi * a.reference.col(t);
    }
    Matrix Wt = (t == 0 && eliminate_x0) ? Matrix(0, 0) : W;
    Vector qt = (t == 0 && eliminate_x0) ? Vector(0) : q;
    Matrix Rt = (t == T) ? Matrix(0, 0) : R;
    Matrix St = Matrix::Zero(nu[t], nx[t]);
    Vector rt = Vector::Zero(nu[t]);
    d_ocp_qp_set_Q(t, ptr(Wt), &qp);
    d_ocp_qp_set_q(t, ptr(qt), &qp);
    d_ocp_qp_set_R(t, ptr(Rt), &qp);
    d_ocp_qp_set_S(t, ptr(St), &qp);
    d_ocp_qp_set_r(t, ptr(rt), &qp);
  }
  // Boxes: finite entries only, an infinite side masked out.
  for (int t = 0; t <= T; ++t) {
    Box& bx = xbox[t];
    Box& bu = ubox[t];
    d_ocp_qp_set_idxbx(t, ptr(bx.index), &qp);
    d_ocp_qp_set_lbx(t, ptr(bx.lower), &qp);
    d_ocp_qp_set_ubx(t, ptr(bx.upper), &qp);
    d_ocp_qp_set_lbx_mask(t, ptr(bx.lower_mask), &qp);
    d_ocp_qp_set_ubx_mask(t, ptr(bx.upper_mask), &qp);
    d_ocp_qp_set_idxbu(t, ptr(bu.index), &qp);
    d_ocp_qp_set_lbu(t, ptr(bu.lower), &qp);
    d_ocp_qp_set_ubu(t, ptr(bu.upper), &qp);
    d_ocp_qp_set_lbu_mask(t, ptr(bu.lower_mask), &qp);
    d_ocp_qp_set_ubu_mask(t, ptr(bu.upper_mask), &qp);
  }
  // General rows of stage t: the pair rows n_e,tᵀC_i x_i,t − n_e,tᵀC_j x_j,t ≥ d_e (r_i + r_j), then
  // the obstacle rows n_kᵀC_i x_i,t ≥ offset_k, all one-sided: ug masked out (the ug value itself
  // is then never read; 0 as placeholder). C, and lg of the obstacle rows, are written by each solve().
  for (int t = 1; t <= T; ++t) {
    const int rows = ng[t];
    std::vector<double> ug(rows, kMasked), lg_mask(rows, 1.0), ug_mask(rows, kMaskOff);
    C = Matrix::Zero(rows, NX);
    lg.assign(rows, 0.0);
    for (int e = 0; e < num_pairs; ++e) lg[e] = p.pair_distance(p.pairs[e]);
    Matrix D = Matrix::Zero(rows, nu[t]);
    d_ocp_qp_set_C(t, ptr(C), &qp);
    d_ocp_qp_set_D(t, ptr(D), &qp);
    d_ocp_qp_set_lg(t, ptr(lg), &qp);
    d_ocp_qp_set_ug(t, ptr(ug), &qp);
    d_ocp_qp_set_lg_mask(t, ptr(lg_mask), &qp);
    d_ocp_qp_set_ug_mask(t, ptr(ug_mask), &qp);
  }
  // Elastic: every pair row soft, lg − s_l ≤ C x, s_l ≥ 0, cost ½ Zl s_l² + zl s_l with Zl = 0
  // (exact L1); zl is the elastic weight, written by set_elastic_weight(). The upper slack s_u
  // belongs to the masked ug side and never binds; it gets the same linear cost so it stays 0.
  if (elastic)
    for (int t = 1; t <= T; ++t) {
      std::vector<int> idxs(num_pairs);
      for (int e = 0; e < num_pairs; ++e) idxs[e] = nbu[t] + nbx[t] + e;  // index in [u box; x box; g]
      std::vector<double> zero(num_pairs, 0.0);
      d_ocp_qp_set_idxs(t, ptr(idxs), &qp);
      d_ocp_qp_set_Zl(t, ptr(zero), &qp);
      d_ocp_qp_set_Zu(t, ptr(zero), &qp);
      d_ocp_qp_set_lls(t, ptr(zero), &qp);
      d_ocp_qp_set_lus(t, ptr(zero), &qp);
    }

  d_ocp_qp_ipm_arg_create(&dim, &arg, arg_mem.reserve(d_ocp_qp_ipm_arg_memsize(&dim)));
  d_ocp_qp_ipm_arg_set_default(to_hpipm(s.mode), &arg);
  int iter_max = s.max_iterations;
  double mu0 = s.mu0, tol_stat = s.tol_stat, tol_eq = s.tol_eq, tol_ineq = s.tol_ineq, tol_comp = s.tol_comp;
  d_ocp_qp_ipm_arg_set_iter_max(&iter_max, &arg);
  d_ocp_qp_ipm_arg_set_mu0(&mu0, &arg);
  d_ocp_qp_ipm_arg_set_tol_stat(&tol_stat, &arg);
  d_ocp_qp_ipm_arg_set_tol_eq(&tol_eq, &arg);
  d_ocp_qp_ipm_arg_set_tol_ineq(&tol_ineq, &arg);
  d_ocp_qp_ipm_arg_set_tol_comp(&tol_comp, &arg);
  int warm = s.warm_start ? 1 : 0;
  d_ocp_qp_ipm_arg_set_warm_start(&warm, &arg);
  // SPEED_ABS leaves both off by default: without them the dynamics multipliers π are not
  // computed and the exit residuals not evaluated, so KKT and the reported residuals would be void.
  int one = 1;
  d_ocp_qp_ipm_arg_set_comp_dual_sol_eq(&one, &arg);
  d_ocp_qp_ipm_arg_set_comp_res_exit(&one, &arg);
  d_ocp_qp_ipm_ws_create(&dim, &arg, &ws, ws_mem.reserve(d_ocp_qp_ipm_ws_memsize(&dim, &arg)));
  ready = true;
}

void HpipmBackend::Impl::set_elastic_weight(double weight) {
  std::vector<double> z(num_pairs, weight);
  for (int t = 1; t <= T; ++t) {
    d_ocp_qp_set_zl(t, ptr(z), &qp);
    d_ocp_qp_set_zu(t, ptr(z), &qp);
  }
}

// The linearization's rows of every stage: pair rows +n_e,tᵀC_i in agent i's columns, −n_e,tᵀC_j in
// agent j's; obstacle rows n_kᵀC_i in agent i's, with their lower bounds (the builder's update()
// has checked that the linearization's obstacle rows are the plan).
void HpipmBackend::Impl::set_general_rows(const Linearization& lin) {
  const Problem& p = *problem;
  for (int t = 1; t <= T; ++t) {
    C.setZero(ng[t], NX);
    for (int e = 0; e < num_pairs; ++e) {
      const auto& pair = p.pairs[e];
      const Vector n = lin.normals[e].col(t - 1);
      const auto& ai = p.agents[pair.i];
      const auto& aj = p.agents[pair.j];
      C.block(e, x_offset[pair.i], 1, ai.state_dim()) = n.transpose() * ai.C;
      C.block(e, x_offset[pair.j], 1, aj.state_dim()) = -n.transpose() * aj.C;
    }
    lg.resize(ng[t]);
    for (int e = 0; e < num_pairs; ++e) lg[e] = p.pair_distance(p.pairs[e]);
    for (std::size_t j = 0; j < obstacles_at[t].size(); ++j) {
      const auto [agent, k] = obstacles_at[t][j];
      const ObstacleRows& rows = lin.obstacle_rows[agent];
      const auto& a = p.agents[agent];
      const int g = num_pairs + static_cast<int>(j);
      C.block(g, x_offset[agent], 1, a.state_dim()) = rows.normals.col(k).transpose() * a.C;
      lg[g] = rows.offsets[k];
    }
    d_ocp_qp_set_C(t, ptr(C), &qp);
    d_ocp_qp_set_lg(t, ptr(lg), &qp);
  }
}

HpipmBackend::HpipmBackend(HpipmSettings settings) : settings_(settings), impl_(std::make_unique<Impl>()) {
  settings_.validate();
}

HpipmBackend::~HpipmBackend() = default;

void HpipmBackend::setup(const Problem& problem) {
  impl_ = std::make_unique<Impl>();
  impl_->builder = std::make_unique<CentralizedQpBuilder>(problem);
  impl_->build(problem, settings_, false);
  impl_->revision = impl_->builder->revision();
}

QpSolveResult HpipmBackend::solve(const Linearization& linearization, const Trajectory& linearization_point) {
  Impl& m = *impl_;
  if (!m.ready) throw InvalidInputError("hpipm", "solve() called before setup()");
  const Problem& p = *m.problem;
  const detail::Stopwatch t0;
  m.builder->update(linearization);  // the centralized QP, for the objective and the layout
  if (m.builder->revision() != m.revision) {  // elastic-ness flipped: new dimensions
    m.build(p, settings_, linearization.is_elastic());
    m.revision = m.builder->revision();
  }
  // Complementarity pairs a multiplier with a gap in metres; elastic rows put multipliers up
  // to μ on the slacks' bounds (μ − λ_pair), so an absolute tol_comp would ask for gaps of
  // tol_comp/μ, out of reach in double precision at μ = 1e6 (MAX_ITER, measured). Scaled by
  // max(1, μ) it bounds the gap as tol_comp does with O(1) multipliers.
  double tol_comp = settings_.tol_comp;
  if (m.elastic) {
    m.set_elastic_weight(linearization.elastic_weight);
    tol_comp *= std::max(1.0, linearization.elastic_weight);
  }
  d_ocp_qp_ipm_arg_set_tol_comp(&tol_comp, &m.arg);

  m.set_general_rows(linearization);
  if (settings_.warm_start && !linearization_point.empty()) {
    Vector x(m.NX), u(m.NU);
    for (int t = 0; t <= m.T; ++t) {
      for (int i = 0; i < p.num_agents(); ++i) {
        x.segment(m.x_offset[i], p.agents[i].state_dim()) = linearization_point.states[i].col(t);
        if (t < m.T) u.segment(m.u_offset[i], p.agents[i].input_dim()) = linearization_point.inputs[i].col(t);
      }
      if (m.nx[t] > 0) d_ocp_qp_sol_set_x(t, x.data(), &m.sol);
      if (t < m.T) d_ocp_qp_sol_set_u(t, u.data(), &m.sol);
    }
  }
  QpSolveResult result;
  result.info.setup_time_s = t0.seconds();

  const detail::Stopwatch t1;
  d_ocp_qp_ipm_solve(&m.qp, &m.sol, &m.arg, &m.ws);
  result.info.solve_time_s = t1.seconds();

  int status = 0, iter = 0;
  double res_stat = 0, res_eq = 0, res_ineq = 0, res_comp = 0;
  d_ocp_qp_ipm_get_status(&m.ws, &status);
  d_ocp_qp_ipm_get_iter(&m.ws, &iter);
  d_ocp_qp_ipm_get_max_res_stat(&m.ws, &res_stat);
  d_ocp_qp_ipm_get_max_res_eq(&m.ws, &res_eq);
  d_ocp_qp_ipm_get_max_res_ineq(&m.ws, &res_ineq);
  d_ocp_qp_ipm_get_max_res_comp(&m.ws, &res_comp);
  result.info.status = map_status(status);
  // SPEED_ABS exits on the complementarity measure alone, so its SUCCESS does not mean the
  // other residuals met their tolerances: check all four exit residuals ourselves (in the
  // relative modes this is HPIPM's own exit test and never fires).
  const bool within = res_stat <= settings_.tol_stat && res_eq <= settings_.tol_eq &&
                      res_ineq <= settings_.tol_ineq && res_comp <= tol_comp;
  if (status == SUCCESS && !within) result.info.status = Status::Inaccurate;
  char text[200];
  std::snprintf(text, sizeof text, "%s%s (mode %s, res_stat %.3g, res_eq %.3g, res_ineq %.3g, res_comp %.3g)",
                status_name(status), status == SUCCESS && !within ? ", residuals above tolerance" : "",
                to_string(settings_.mode), res_stat, res_eq, res_ineq, res_comp);
  result.info.solver_status = text;
  result.info.iterations = iter;
  result.info.primal_residual = std::max(res_eq, res_ineq);
  result.info.dual_residual = res_stat;

  // Back to the centralized QP. HPIPM's stationarity (d_ocp_qp_res_compute):
  //   RSQ·[u;x] + rq + BAbt·π_t − [0; π_t−1] + J_b(λ_ub − λ_lb) + DCᵀ(λ_ug − λ_lg) = 0,
  // while the centralized rows read x_t+1 − A x_t − B u_t = rhs. So (kkt.hpp, OSQP's sign)
  // dynamics duals are −π, pair-row duals λ_ug − λ_lg, bound duals λ_ub − λ_lb.
  const QpLayout& layout = m.builder->layout();
  Vector z(layout.num_variables());
  Vector row_duals = Vector::Zero(layout.num_rows());
  Vector bound_duals = Vector::Zero(layout.num_variables());
  Vector x(m.NX), u(m.NU), pi(m.NX);
  const int max_ng = *std::max_element(m.ng.begin(), m.ng.end());
  Vector lam_lg(max_ng), lam_ug(max_ng), slack(m.num_pairs), lam_ls(m.num_pairs);
  std::vector<double> lam_l, lam_u;
  for (int t = 0; t <= m.T; ++t) {
    if (t < m.T) {
      d_ocp_qp_sol_get_u(t, &m.sol, u.data());
      d_ocp_qp_sol_get_pi(t, &m.sol, pi.data());
      const Box& bu = m.ubox[t];
      lam_l.assign(bu.size() + 1, 0.0);
      lam_u.assign(bu.size() + 1, 0.0);
      d_ocp_qp_sol_get_lam_lbu(t, &m.sol, lam_l.data());
      d_ocp_qp_sol_get_lam_ubu(t, &m.sol, lam_u.data());
      Vector ubd = Vector::Zero(m.NU);
      for (int k = 0; k < bu.size(); ++k) ubd(bu.index[k]) = lam_u[k] - lam_l[k];
      for (int i = 0; i < p.num_agents(); ++i) {
        const int mi = p.agents[i].input_dim(), ni = p.agents[i].state_dim();
        z.segment(layout.input_index(i, t), mi) = u.segment(m.u_offset[i], mi);
        bound_duals.segment(layout.input_index(i, t), mi) = ubd.segment(m.u_offset[i], mi);
        row_duals.segment(layout.dynamics_row(i, t), ni) = -pi.segment(m.x_offset[i], ni);
      }
    }
    if (t >= 1) {
      d_ocp_qp_sol_get_x(t, &m.sol, x.data());
      const Box& bx = m.xbox[t];
      lam_l.assign(bx.size() + 1, 0.0);
      lam_u.assign(bx.size() + 1, 0.0);
      d_ocp_qp_sol_get_lam_lbx(t, &m.sol, lam_l.data());
      d_ocp_qp_sol_get_lam_ubx(t, &m.sol, lam_u.data());
      Vector xbd = Vector::Zero(m.NX);
      for (int k = 0; k < bx.size(); ++k) xbd(bx.index[k]) = lam_u[k] - lam_l[k];
      for (int i = 0; i < p.num_agents(); ++i) {
        const int ni = p.agents[i].state_dim();
        z.segment(layout.state_index(i, t), ni) = x.segment(m.x_offset[i], ni);
        bound_duals.segment(layout.state_index(i, t), ni) = xbd.segment(m.x_offset[i], ni);
      }
      if (m.ng[t] > 0) {
        d_ocp_qp_sol_get_lam_lg(t, &m.sol, lam_lg.data());
        d_ocp_qp_sol_get_lam_ug(t, &m.sol, lam_ug.data());
        for (int e = 0; e < m.num_pairs; ++e) row_duals(layout.pair_row(e, t)) = lam_ug(e) - lam_lg(e);
        for (std::size_t j = 0; j < m.obstacles_at[t].size(); ++j) {
          const auto [agent, k] = m.obstacles_at[t][j];
          const int g = m.num_pairs + static_cast<int>(j);
          row_duals(layout.obstacle_row(agent, k)) = lam_ug(g) - lam_lg(g);
        }
      }
      if (m.elastic && m.num_pairs > 0) {  // s_l, and its bound's multiplier (negative: lower side)
        d_ocp_qp_sol_get_sl(t, &m.sol, slack.data());
        d_ocp_qp_sol_get_lam_ls(t, &m.sol, lam_ls.data());
        for (int e = 0; e < m.num_pairs; ++e) {
          z(layout.slack_index(e, t)) = slack(e);
          bound_duals(layout.slack_index(e, t)) = -lam_ls(e);
        }
      }
    }
  }
  detail::fill_solution(*m.builder, z, row_duals, bound_duals, result);
  return result;
}

}  // namespace turboadmm
