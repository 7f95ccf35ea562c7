#include "turboadmm/backends/admm/agent_qp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SparseCore>
#include <cmath>
#include <qpOASES.hpp>

#include "backends/admm/condensing.hpp"
#include "backends/admm/working_set_maps.hpp"
#include "common/spd_inverse.hpp"
#include "common/vector_kernels.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

using detail::RowMajorMatrix;
using detail::WorkingSetKey;
using CscMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// qpOASES reads |bound| ≥ INFTY as "no bound".
double to_qpoases_bound(double b) {
  if (std::isinf(b)) return b > 0 ? qpOASES::INFTY : -qpOASES::INFTY;
  return b;
}

Status to_status(qpOASES::returnValue rv, const qpOASES::QProblem& qp) {
  if (rv == qpOASES::SUCCESSFUL_RETURN) return Status::Solved;
  if (rv == qpOASES::RET_MAX_NWSR_REACHED) return Status::MaxIterations;
  if (qp.isInfeasible() || rv == qpOASES::RET_INIT_FAILED_INFEASIBILITY ||
      rv == qpOASES::RET_HOTSTART_STOPPED_INFEASIBILITY || rv == qpOASES::RET_QP_INFEASIBLE)
    return Status::PrimalInfeasible;
  return Status::NumericalFailure;
}

qpOASES::Options quiet_options(QpoasesPreset preset) {
  qpOASES::Options o;
  if (preset == QpoasesPreset::Mpc) o.setToMPC();
  if (preset == QpoasesPreset::Reliable) o.setToReliable();
  o.printLevel = qpOASES::PL_NONE;
  o.enableEqualities = qpOASES::BT_TRUE;  // dynamics rows stay in the working set
  return o;
}

}  // namespace

const char* to_string(AgentQpForm form) { return form == AgentQpForm::Sparse ? "sparse" : "condensed"; }

const char* to_string(QpoasesPreset preset) {
  switch (preset) {
    case QpoasesPreset::Mpc: return "mpc";
    case QpoasesPreset::Default: return "default";
    case QpoasesPreset::Reliable: return "reliable";
  }
  return "unknown";
}

namespace {

// C = A B or C += A B (column-major, C sized here when not accumulating) by the vector kernels.
void multiply_into(const Matrix& A, const Matrix& B, Matrix& C, bool accumulate = false) {
  if (!accumulate) C.resize(A.rows(), B.cols());
  detail::kernels::multiply(A.rows(), A.cols(), B.cols(), A.data(), A.rows(), B.data(), B.rows(), C.data(), C.rows(),
                            accumulate);
}

// M ← (M + Mᵀ)/2 in place (no temporary).
template <class M>
void symmetrize(M& A) {
  for (Eigen::Index j = 0; j < A.cols(); ++j)
    for (Eigen::Index i = j + 1; i < A.rows(); ++i) A(i, j) = A(j, i) = 0.5 * (A(i, j) + A(j, i));
}

}  // namespace

struct AgentQp::Impl {
  int n, m, T, nz;  // nz = (n+m)T: variables of the sparse form (z order)
  int nV, nC;        // what qpOASES sees
  // Obstacle rows (set_obstacle_rows): rows nT..nC−1 after the nT = n·T dynamics (sparse) or
  // state-box (condensed) rows, row k on x at obstacle_steps[k]: (nᵀC) x_t ≥ offset.
  int nT, nO;
  std::vector<int> obstacle_steps;
  Matrix obstacle_nc;       // nO × n: row k is n_kᵀ C
  Vector obstacle_offsets;  // nO
  std::vector<int> obstacle_lengths;  // condensed: row k is zero past its first t_k·m columns
  Vector obstacle_lambda;   // nO: the last solution's multipliers (≥ 0)
  RowMajorMatrix Rows;      // condensed with obstacle rows: [Γ; the obstacle rows], nC × nV
  CscMatrix Rows_sparse;    // … for qpOASES
  bool matrices_changed = false;  // qpOASES's constraint matrix is new: its next call is an init
  AgentQpOptions options;
  // qpOASES keeps pointers to the matrices (shallow copies): they live here, never reallocated.
  CscMatrix H, E;  // sparse form: H block diagonal, E block bidiagonal
  RowMajorMatrix Hc, Gamma;  // condensed form: Hessian on u, and x = φ + Γ u (nT × mT)
  // qpOASES's own copy of Hc: its regularisation (the MPC preset's) adds ε‖H‖ to the diagonal of
  // the matrix it is given, in place and for good, which must never reach Hc, its inverse or
  // the maps (1e-8-relative wrong answers after a Hessian change otherwise). Refreshed from Hc
  // at every change; qpOASES's next call is then an init (which drops its regularisation).
  RowMajorMatrix Hc_qpoases;
  CscMatrix Gamma_sparse;    // Γ for qpOASES: block lower triangular, zeros of B kept out
  Matrix Hinv;               // Hc⁻¹, for the working-set maps
  // Hessian changes of low rank update Hinv (and HinvG) by the Woodbury identity; every
  // kWoodburyRefresh-th change, or one of higher rank, refactors Hc instead (bounds the drift).
  int woodbury_updates = 0;
  std::vector<Matrix> Hx;    // the state Hessians H_t the QP was built with
  std::unique_ptr<qpOASES::SymmetricMatrix> H_qp;
  std::unique_ptr<qpOASES::Matrix> E_qp;
  Vector lb, ub, lbA, ubA;  // qpOASES bounds and row bounds
  Vector phi;               // condensed: free response [A x0; A² x0; …]
  Vector Hphi;              // condensed: H̄ φ, the constant part of the state gradient
  Vector g, gx;             // qpOASES gradient; condensed: scratch for the state gradient
  Vector w;                 // qpOASES solution
  Vector z;                 // last solution in z order (map answers: filled from w when asked, z_stale)
  bool z_stale = false;
  qpOASES::QProblem qp;
  qpOASES::Bounds guessed_bounds;
  qpOASES::Constraints guessed_rows;
  Vector warm_primal, warm_dual;
  // change_state_hessians(): the last solution's working set and primal, the next init's guess.
  bool kept = false;
  qpOASES::Bounds kept_bounds;
  qpOASES::Constraints kept_rows;
  Vector kept_primal;
  // Working-set maps (condensed form, docs/design.md §4.3): the gradient's model g(s) = g_c + G s
  // (set_gradient_model), and the explicit solution maps of the last working sets.
  AgentModel agent;  // dynamics and boxes the maps' answers are checked against
  bool has_model = false;
  Matrix model_h0, model_P;  // state gradient h_t = h0_t + P s_t
  Matrix G;                  // Γᵀ (I ⊗ P): ∂g/∂s
  Vector g_c;                // Γᵀ (vec h0 + H̄ φ)
  Matrix HinvG;              // Hinv G
  Vector Hinv_gc;            // Hinv g_c
  bool model_dirty = false;  // G (and so HinvG) belong to an old model
  bool hinv_g_dirty = false; // HinvG belongs to an old Hinv (a refactored Hessian)
  detail::WorkingSetMaps maps;
  bool map_pending = false;  // the last qpOASES solution's working set is not in the maps yet
  // The working set of the last solution, by qpOASES or by a map (the guess after a Hessian change).
  WorkingSetKey last_key;
  bool has_last_key = false;
  // The parameter of the last map attempt, and whether qpOASES's last solution was at that
  // parameter's gradient (then the map of its working set is anchored there).
  Vector last_s, anchor_s, anchor_g;
  bool has_last_s = false, anchored = false;
  bool maps_dirty = false;  // G, g_c and the maps belong to an old Hessian or model
  bool parameters_dirty = false;  // g_c and the maps' constraint values belong to an old x0 or h0
  Vector key_scratch_b, key_scratch_r, dual_scratch;
  Matrix nc_scratch;
  Matrix low_rank_u;  // update_condensed(): the change's factors ΔHc = U D Uᵀ, first low_rank columns
  Vector low_rank_d;
  Eigen::Index low_rank = 0;
  Matrix inverse_work;  // spd_inverse's scratch
  // update_condensed()'s and woodbury_update()'s scratch (sized at the first change).
  Matrix dH_scratch, UD_scratch, Ut_scratch, dHc_scratch, U_scratch, W_scratch, Z_scratch, ZG_scratch;
  Matrix map_states, map_inputs;  // the last map answer (when the caller gives no matrices of its own)

  Impl(const AgentModel& a, int horizon, const std::vector<Matrix>& state_hessians, const AgentQpOptions& o,
       const Impl* twin, const std::vector<int>& row_steps)
      : n(a.state_dim()), m(a.input_dim()), T(horizon), nz(horizon * (n + m)),
        nV(o.form == AgentQpForm::Sparse ? nz : horizon * m),
        nC(horizon * n + static_cast<int>(row_steps.size())), nT(horizon * n),
        nO(static_cast<int>(row_steps.size())), obstacle_steps(row_steps), options(o),
        qp(nV, nC), guessed_bounds(nV), guessed_rows(nC), kept_bounds(nV), kept_rows(nC), agent(a),
        maps(o.working_set_maps) {
    if (static_cast<int>(state_hessians.size()) != T)
      throw InvalidInputError("agent_qp.state_hessians", "need one per step t = 1..T");
    for (const int t : row_steps)
      if (t < 1 || t > T) throw InvalidInputError("agent_qp.obstacle_steps", "steps must be in 1..T");
    obstacle_nc.setZero(nO, n);
    obstacle_offsets.setZero(nO);
    obstacle_lambda.setZero(nO);
    for (const int t : row_steps) obstacle_lengths.push_back(t * m);
    if (o.form == AgentQpForm::Sparse)
      build_sparse(a, state_hessians);
    else
      build_condensed(a, state_hessians, twin != nullptr && twin->same_hessian(a, state_hessians) ? twin : nullptr);
    Hx = state_hessians;
    qp.setOptions(quiet_options(o.preset));  // sets qpOASES's global print level: call outside parallel regions
    guessed_bounds.setupAllFree();
    guessed_rows.setupAllInactive();
    if (o.form == AgentQpForm::Sparse)  // the dynamics equalities: active
      for (int r = 0; r < nT; ++r) guessed_rows.setupConstraint(r, qpOASES::ST_LOWER);
    warm_primal.setZero(nV);
    warm_dual.setZero(nV + nC);
    g.setZero(nV);
    w.setZero(nV);
    z.setZero(nz);
  }

  int u_index(int t) const { return t * (n + m); }            // u_t in z, t = 0..T−1
  int x_index(int t) const { return (t - 1) * (n + m) + m; }  // x_t in z, t = 1..T

  void box_bounds(const AgentModel& a, Vector& lo, Vector& hi, bool inputs) const {
    const int d = inputs ? m : n;
    lo.resize(T * d);
    hi.resize(T * d);
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < d; ++k) {
        lo[t * d + k] = to_qpoases_bound(inputs ? a.u_min[k] : a.x_min[k]);
        hi[t * d + k] = to_qpoases_bound(inputs ? a.u_max[k] : a.x_max[k]);
      }
  }

  void build_sparse(const AgentModel& a, const std::vector<Matrix>& state_hessians) {
    RowMajorMatrix Hd = RowMajorMatrix::Zero(nz, nz), Ed = RowMajorMatrix::Zero(nC, nz);
    ubA.resize(nC);
    Vector ulo, uhi, xlo, xhi;
    box_bounds(a, ulo, uhi, true);
    box_bounds(a, xlo, xhi, false);
    lb.resize(nz);
    ub.resize(nz);
    lbA.setZero(nC);
    for (int t = 0; t < T; ++t) {
      const int iu = u_index(t), ix = x_index(t + 1);
      Hd.block(iu, iu, m, m) = a.R;
      Hd.block(ix, ix, n, n) = state_hessians[t];
      lb.segment(iu, m) = ulo.segment(t * m, m);
      ub.segment(iu, m) = uhi.segment(t * m, m);
      lb.segment(ix, n) = xlo.segment(t * n, n);
      ub.segment(ix, n) = xhi.segment(t * n, n);
      // Row block t: x_t+1 − A x_t − B u_t = (A x0 at t = 0, else 0).
      const int row = t * n;
      Ed.block(row, ix, n, n).setIdentity();
      Ed.block(row, iu, n, m) = -a.B;
      if (t == 0)
        lbA.segment(row, n) = a.A * a.x0;
      else
        Ed.block(row, x_index(t), n, n) = -a.A;
    }
    ubA.head(nT) = lbA.head(nT);
    for (int k = 0; k < nO; ++k) Ed.row(nT + k).segment(x_index(obstacle_steps[k]), n) = obstacle_nc.row(k);
    obstacle_bounds();
    H = Hd.sparseView();
    E = Ed.sparseView();
    H.makeCompressed();
    E.makeCompressed();
    auto Hs = std::make_unique<qpOASES::SymSparseMat>(nz, nz, H.innerIndexPtr(), H.outerIndexPtr(), H.valuePtr());
    Hs->createDiagInfo();
    H_qp = std::move(Hs);
    E_qp = std::make_unique<qpOASES::SparseMatrix>(nC, nz, E.innerIndexPtr(), E.outerIndexPtr(), E.valuePtr());
  }

  // Whether an agent with dynamics and costs `a` and these state Hessians has this QP's condensed
  // Hessian: the same A, B, R and H_t, exactly (a fleet of identical agents, before their
  // copies differ).
  bool same_hessian(const AgentModel& a, const std::vector<Matrix>& state_hessians) const {
    if (options.form != AgentQpForm::Condensed || a.state_dim() != n || a.input_dim() != m ||
        static_cast<int>(state_hessians.size()) != T || Hinv.rows() != nV)
      return false;
    if (a.A != agent.A || a.B != agent.B || a.R != agent.R) return false;
    for (int t = 0; t < T; ++t)
      if (state_hessians[t] != Hx[t]) return false;
    return true;
  }

  // With a twin (same_hessian): its Γ, Hc and Hc⁻¹ copied instead of built (~600 k
  // instructions an agent at T = 20); φ and the bounds are this agent's own (they depend on x0).
  void build_condensed(const AgentModel& a, const std::vector<Matrix>& state_hessians, const Impl* twin) {
    if (twin != nullptr) {
      Gamma = twin->Gamma;
      detail::free_response(a, T, phi);
      Hc = twin->Hc;
      Hinv = twin->Hinv;
    } else {
      detail::condense_dynamics(a, T, Gamma, phi);
      // Hc = R̄ + Σ_t Γ_tᵀ H_t Γ_t step by step (Γ_t, the rows of x_t, is nonzero in its first
      // (t + 1)·m columns only): O(T³ n m²) instead of the dense Γᵀ H̄ Γ's O(T³ n² m).
      Hc = RowMajorMatrix::Zero(nV, nV);
      for (int t = 0; t < T; ++t) {
        Hc.block(t * m, t * m, m, m) = a.R;
        const int k = (t + 1) * m;
        const auto G_t = Gamma.block(t * n, 0, n, k);
        const Matrix HG = state_hessians[t] * G_t;
        Hc.topLeftCorner(k, k).noalias() += G_t.transpose() * HG;
      }
      Hc = 0.5 * (Hc + Hc.transpose()).eval();
      invert_hessian();
    }
    box_bounds(a, lb, ub, true);
    follow_free_response(a, state_hessians);
    gx.setZero(T * n);
    Hc_qpoases = Hc;
    H_qp = std::make_unique<qpOASES::SymDenseMat>(nV, nV, nV, Hc_qpoases.data());
    if (twin != nullptr) {
      Gamma_sparse = twin->Gamma_sparse;
    } else {
      Gamma_sparse = Gamma.sparseView();
      Gamma_sparse.makeCompressed();
    }
    if (nO > 0) {
      build_obstacle_rows();
    } else {
      E_qp = std::make_unique<qpOASES::SparseMatrix>(nC, nV, Gamma_sparse.innerIndexPtr(),
                                                     Gamma_sparse.outerIndexPtr(), Gamma_sparse.valuePtr());
    }
  }

  // Condensed: the obstacle rows (nᵀC) Γ_t below Γ, and qpOASES's matrix of [Γ; them].
  void build_obstacle_rows() {
    Rows.resize(nC, nV);
    Rows.topRows(nT) = Gamma;
    for (int k = 0; k < nO; ++k) {
      const int t = obstacle_steps[k];
      Rows.row(nT + k).setZero();
      Rows.row(nT + k).head(t * m).noalias() =
          obstacle_nc.row(k) * Gamma.block((t - 1) * n, 0, n, t * m);
    }
    Rows_sparse = Rows.sparseView();
    Rows_sparse.makeCompressed();
    E_qp = std::make_unique<qpOASES::SparseMatrix>(nC, nV, Rows_sparse.innerIndexPtr(), Rows_sparse.outerIndexPtr(),
                                                   Rows_sparse.valuePtr());
    obstacle_bounds();
  }

  // lbA, ubA of the obstacle rows: (nᵀC) x_t ≥ offset, less (nᵀC) φ_t in the condensed form.
  void obstacle_bounds() {
    for (int k = 0; k < nO; ++k) {
      double lo = obstacle_offsets[k];
      if (options.form == AgentQpForm::Condensed)
        lo -= obstacle_nc.row(k).dot(phi.segment((obstacle_steps[k] - 1) * n, n));
      lbA[nT + k] = lo;
      ubA[nT + k] = qpOASES::INFTY;
    }
  }

  // New normals (d_p × nO, unit) and offsets of the obstacle rows on the positions C x_t. The
  // last solution's working set is kept as the next init's guess (qpOASES's matrix changed).
  void set_obstacle_rows(const Matrix& normals, const Vector& offsets) {
    if (normals.cols() != nO || offsets.size() != nO || normals.rows() != agent.C.rows())
      throw InvalidInputError("agent_qp.obstacle_rows", "need d_p x rows normals and one offset per row");
    if (nO == 0) return;
    nc_scratch.noalias() = normals.transpose() * agent.C;
    if (obstacle_nc == nc_scratch && obstacle_offsets == offsets) return;
    keep_working_set();
    obstacle_nc = nc_scratch;
    obstacle_offsets = offsets;
    if (options.form == AgentQpForm::Sparse)
      build_sparse(agent, Hx);
    else
      build_obstacle_rows();
    matrices_changed = true;
    invalidate_maps();
  }

  // Condensed: Hc = R̄ + Σ_t Γ_tᵀ H_t Γ_t changes by Γ_tᵀ ΔH_t Γ_t for each changed step (Γ_t,
  // the rows of x_t, is nonzero in its first t·m columns only), in place (qpOASES keeps a
  // pointer to its copy). A rebuild costs O(T³) (Γᵀ H̄ Γ); this, O(t²) per changed step. Hinv follows
  // by the Woodbury identity when the change has low rank (a copy joining or leaving at a few
  // steps: rank d_p each), else by a new factorization.
  void update_condensed(const std::vector<Matrix>& state_hessians) {
    low_rank_u.resize(nV, static_cast<Eigen::Index>(n) * T);  // allocates only the first time
    low_rank_d.resize(static_cast<Eigen::Index>(n) * T);
    low_rank = 0;
    for (int t = 0; t < T; ++t) {
      if (state_hessians[t] == Hx[t]) continue;  // most steps keep their copies
      dH_scratch = state_hessians[t] - Hx[t];
      const int k = (t + 1) * m;
      Hphi.segment(t * n, n).noalias() += dH_scratch * phi.segment(t * n, n);
      append_low_rank(dH_scratch, Gamma.block(t * n, 0, n, k));
    }
    // Σ_t Γ_tᵀ ΔH_t Γ_t = U D Uᵀ: one product (ΔH_t's eigenvalues below 1e-12 of its largest
    // are left out of both, so Hc and its inverse stay consistent).
    const auto U = low_rank_u.leftCols(low_rank);
    UD_scratch.noalias() = U * low_rank_d.head(low_rank).asDiagonal();
    Ut_scratch = U.transpose();
    multiply_into(UD_scratch, Ut_scratch, dHc_scratch);
    Hc += dHc_scratch;  // (row-major += column-major: Eigen adds entry by entry)
    symmetrize(Hc);
    Hc_qpoases = Hc;  // same size: qpOASES's pointer stays valid
    if (!woodbury_update()) refactor();
    invalidate_maps();
  }

  // ΔH_t = V Λ Vᵀ: its nonzero eigenpairs, as columns Γ_tᵀ v of U and entries λ of D
  // (ΔHc = U D Uᵀ).
  void append_low_rank(const Matrix& dH, const Eigen::Block<RowMajorMatrix>& G_t) {
    if (dH.isDiagonal(0.0)) {  // a copy joining or leaving with C a selector: ρ·Δdegree on the positions
      for (int r = 0; r < n; ++r) {
        if (dH(r, r) == 0.0) continue;
        const Eigen::Index R = low_rank++;
        low_rank_u.col(R).setZero();
        low_rank_u.col(R).head(G_t.cols()) = G_t.row(r).transpose();
        low_rank_d[R] = dH(r, r);
      }
      return;
    }
    const Eigen::SelfAdjointEigenSolver<Matrix> eig(dH);
    const double scale = eig.eigenvalues().cwiseAbs().maxCoeff();
    for (int r = 0; r < n; ++r) {
      const double lambda = eig.eigenvalues()[r];
      if (std::abs(lambda) <= 1e-12 * scale) continue;
      const Eigen::Index R = low_rank++;
      low_rank_u.col(R).setZero();
      low_rank_u.col(R).head(G_t.cols()).noalias() = G_t.transpose() * eig.eigenvectors().col(r);
      low_rank_d[R] = lambda;
    }
  }

  // (Hc + U D Uᵀ)⁻¹ = Hinv − W K⁻¹ Wᵀ, W = Hinv U, K = D⁻¹ + Uᵀ W; HinvG likewise. False (Hinv
  // untouched) when refactoring is due: rank too high for the update to pay, the periodic
  // refresh, or a capacitance matrix K that is numerically singular.
  bool woodbury_update() {
    constexpr int kWoodburyRefresh = 8;
    const Eigen::Index R = low_rank;
    const auto U = low_rank_u.leftCols(R);
    if (R == 0) return true;
    if (2 * R > nV || ++woodbury_updates >= kWoodburyRefresh) return false;
    Matrix& W = W_scratch;
    U_scratch = U;
    multiply_into(Hinv, U_scratch, W);
    Matrix K = U.transpose() * W;
    K.diagonal() += low_rank_d.head(R).cwiseInverse();
    const Eigen::FullPivLU<Matrix> lu(K);
    if (lu.rank() < R || lu.rcond() < 1e-10) return false;
    // Z = −K⁻¹ Wᵀ once: Hinv += W Z, and HinvG += W (Z G) (= −W K⁻¹ Uᵀ Hinv G).
    Z_scratch = -lu.solve(W.transpose());
    const bool follow_hinv_g = !(model_dirty || hinv_g_dirty || HinvG.size() == 0);
    if (follow_hinv_g) multiply_into(Z_scratch, G, ZG_scratch);
    multiply_into(W, Z_scratch, Hinv, true);
    symmetrize(Hinv);
    if (follow_hinv_g)
      multiply_into(W, ZG_scratch, HinvG, true);
    else
      hinv_g_dirty = true;  // recomputed from Hinv when the maps are next reset
    return true;
  }

  // Hinv = Hc⁻¹. Hc = R̄ + Σ Γ_tᵀ H_t Γ_t is positive definite (R is); should rounding say
  // otherwise, the LDLᵀ solve Eigen offers for semidefinite matrices.
  void invert_hessian() {
    if (!detail::spd_inverse(Hc, Hinv, inverse_work)) Hinv = Hc.ldlt().solve(Matrix::Identity(nV, nV));
  }

  void refactor() {
    woodbury_updates = 0;
    invert_hessian();
    hinv_g_dirty = true;
  }

  void set_gradient_model(const Matrix& h0, const Matrix& P) {
    if (h0.rows() != n || h0.cols() != T || P.rows() != n)
      throw InvalidInputError("agent_qp.gradient_model", "h0 must be n x T and P have n rows");
    model_h0 = h0;
    model_P = P;
    has_model = options.form == AgentQpForm::Condensed;
    model_dirty = true;
    invalidate_maps();
  }

  // The maps (and G, g_c) are rebuilt at the next map solve, in the caller's parallel agent
  // update rather than where the Hessian changes (serial in the ADMM loop).
  void invalidate_maps() {
    maps_dirty = has_model;
    map_pending = has_model && has_last_key;
    anchored = has_last_s = false;  // solutions of the old Hessian
  }

  // G and g_c from the model (G only when the model changed: it does not depend on the
  // Hessian), H⁻¹G and H⁻¹g_c, and the maps emptied (their H⁻¹ or model changed). The last
  // solution's working set goes back in first (map_pending): after a small change of H it is
  // usually still optimal.
  void reset_maps() {
    maps_dirty = parameters_dirty = false;
    if (model_dirty) {
      const Eigen::Index d = model_P.cols();
      G.resize(nV, d * T);
      for (int t = 0; t < T; ++t) G.middleCols(t * d, d).noalias() = Gamma.middleRows(t * n, n).transpose() * model_P;
    }
    if (model_dirty || hinv_g_dirty) multiply_into(Hinv, G, HinvG);
    model_dirty = hinv_g_dirty = false;
    constant_gradient();
    maps.reset(detail::CondensedQpView{&Hinv, &HinvG, &Hinv_gc, nO > 0 ? &Rows : &Gamma, &lb, &ub, &lbA, &ubA, n, m,
                                       nO > 0 ? &obstacle_lengths : nullptr});
  }

  // A new start x0 and tracking term h0 (a control step): the structure — Γ, the Hessian and its
  // inverse, H⁻¹G, qpOASES's matrices and working set, the maps' factorizations — stays; what
  // depends on x0 (φ, H̄φ, the state boxes on Γu) follows now, g_c and the maps' constraint
  // values at the next map solve (follow_parameters).
  void update_parameters(const Vector& x0, const Matrix& h0) {
    if (x0.size() != n) throw InvalidInputError("agent_qp.x0", "must have n entries");
    if (has_model && (h0.rows() != n || h0.cols() != T))
      throw InvalidInputError("agent_qp.h0", "must be n x T");
    agent.x0 = x0;
    if (options.form == AgentQpForm::Sparse) {
      lbA.head(n) = agent.A * x0;
      ubA.head(n) = lbA.head(n);
    } else {
      detail::free_response(agent, T, phi);
      follow_free_response(agent, Hx);
    }
    if (has_model) model_h0 = h0;
    parameters_dirty = has_model;
    anchored = has_last_s = false;  // solutions of the old parameters
  }

  // After update_parameters(): g_c and H⁻¹g_c anew, the kept maps' active constraint values.
  void follow_parameters() {
    parameters_dirty = false;
    constant_gradient();
    maps.follow_bounds();
  }

  // Condensed: what φ (the free response from x0) enters — H̄φ and the state boxes on Γu,
  // shifted by φ (infinite stays infinite).
  void follow_free_response(const AgentModel& a, const std::vector<Matrix>& state_hessians) {
    Hphi.resize(T * n);
    for (int t = 0; t < T; ++t) Hphi.segment(t * n, n).noalias() = state_hessians[t] * phi.segment(t * n, n);
    Vector lo, hi;
    box_bounds(a, lo, hi, false);
    lbA.resize(nC);
    ubA.resize(nC);
    lbA.head(nT) = lo;
    ubA.head(nT) = hi;
    for (int r = 0; r < T * n; ++r) {
      if (lbA[r] > -qpOASES::INFTY) lbA[r] -= phi[r];
      if (ubA[r] < qpOASES::INFTY) ubA[r] -= phi[r];
    }
    obstacle_bounds();
  }

  // The gradient model's constant part g_c = Γᵀ(vec h0 + H̄φ) and H⁻¹g_c.
  void constant_gradient() {
    Vector gx_c = model_h0.reshaped();
    gx_c += Hphi;
    g_c.noalias() = Gamma.transpose() * gx_c;
    Hinv_gc.noalias() = Hinv * g_c;
  }

  // qpOASES solved at g(last_s) (the engine's qpOASES calls follow a failed map attempt at the
  // same parameter): the map of its working set is anchored there.
  void capture_anchor() {
    anchored = false;
    if (!has_model || !has_last_s || maps_dirty) return;
    anchor_g = g_c;
    anchor_g.noalias() += G * last_s;
    const double scale = std::max(1.0, g.lpNorm<Eigen::Infinity>());
    if ((anchor_g - g).lpNorm<Eigen::Infinity>() > 1e-12 * scale) return;
    anchor_s = last_s;
    anchored = true;
  }

  // The working set of qpOASES's current solution.
  void read_qpoases_key() {
    key_scratch_b.resize(nV);
    key_scratch_r.resize(nC);
    qp.getWorkingSetBounds(key_scratch_b.data());
    qp.getWorkingSetConstraints(key_scratch_r.data());
    last_key.resize(nV + nC);
    for (int i = 0; i < nV; ++i) last_key[i] = static_cast<signed char>(std::lround(key_scratch_b[i]));
    for (int r = 0; r < nC; ++r) last_key[nV + r] = static_cast<signed char>(std::lround(key_scratch_r[r]));
    has_last_key = true;
  }

  // qpOASES's gradient from a gradient in z order.
  void set_gradient(const Vector& g_z) {
    if (options.form == AgentQpForm::Sparse) {
      g = g_z;
      return;
    }
    for (int t = 0; t < T; ++t) {
      g.segment(t * m, m) = g_z.segment(u_index(t), m);
      gx.segment(t * n, n) = g_z.segment(x_index(t + 1), n);
    }
    gx += Hphi;
    g.noalias() += Gamma_sparse.transpose() * gx;  // g_u + Γᵀ(g_x + H̄φ)
  }

  void store_solution() {
    qp.getPrimalSolution(w.data());
    if (nO > 0) {
      dual_scratch.resize(nV + nC);  // allocates only the first time
      qp.getDualSolution(dual_scratch.data());
      obstacle_lambda = dual_scratch.tail(nO);
    }
    if (options.form == AgentQpForm::Condensed) {
      read_qpoases_key();
      map_pending = has_model;
      capture_anchor();
      if (anchored) polish();
    }
    unpack_w();
  }

  // qpOASES's answer replaced by its working set's exact KKT solution where that is certified
  // optimal (its map, anchored at this parameter): qpOASES's own can be 1e-8-relative off
  // (regularised, or after an init from a guessed working set). Its map joins the maps now.
  void polish() {
    maps.insert(last_key, {&anchor_s});
    map_pending = anchored = false;
    const detail::AgentBoxes boxes{&agent, T};
    if (const WorkingSetKey* key = maps.solve(anchor_s, boxes, w, map_states, map_inputs)) last_key = *key;
  }

  // z from w (condensed: states by x = φ + Γ u).
  void unpack_w() {
    z_stale = false;
    if (options.form == AgentQpForm::Sparse) {
      z = w;
      return;
    }
    gx.noalias() = Gamma_sparse * w;  // reuse as the states' scratch
    fill_z_from_states();
  }

  // Condensed: z from w and gx = Γ w; adds φ to gx.
  void fill_z_from_states() {
    gx += phi;
    for (int t = 0; t < T; ++t) {
      z.segment(u_index(t), m) = w.segment(t * m, m);
      z.segment(x_index(t + 1), n) = gx.segment(t * n, n);
    }
  }

  // A map answer's z, computed only when asked for (the ADMM engine takes the states and
  // inputs the maps wrote, and never reads z).
  const Vector& solution() {
    if (z_stale) unpack_w();
    return z;
  }

  // The working-set maps at parameter s; Solved (0 iterations) only with a proven optimum, then
  // written into states (n × (T+1)) and inputs (m × T).
  AgentQpOutcome by_working_set(const Eigen::Ref<const Vector>& s_param, Matrix& states, Matrix& inputs) {
    AgentQpOutcome out;  // Unsolved unless proven optimal
    if (!has_model) return out;
    const long built_before = maps.built();
    if (maps_dirty) reset_maps();
    if (parameters_dirty) follow_parameters();
    if (s_param.size() != G.cols())
      throw InvalidInputError("agent_qp.parameter", "size must match the gradient model (d x T)");
    if (map_pending) {
      detail::WorkingSetMaps::Anchor anchor;
      if (anchored) anchor = {&anchor_s};
      maps.insert(last_key, anchor);
      map_pending = anchored = false;
    } else if (maps.empty()) {
      // No working set known yet (the first solve): start from the empty one, the unconstrained
      // optimum; the active-set steps take it from there.
      maps.insert(WorkingSetKey(nV + nC, 0), {});
    }
    last_s = s_param;
    has_last_s = true;
    const detail::AgentBoxes boxes{&agent, T};
    const WorkingSetKey* key = maps.solve(s_param, boxes, w, states, inputs);
    const int steps = options.predicted_working_sets;
    if (key == nullptr && (steps > 0 || options.dual_active_set))
      key = maps.predict(s_param, boxes, steps, options.dual_active_set, w, states, inputs);
    out.maps_built = static_cast<int>(maps.built() - built_before);
    if (key == nullptr) return out;
    last_key = *key;
    has_last_key = true;
    z_stale = true;  // w holds the answer
    for (int k = 0; k < nO; ++k) obstacle_lambda[k] = maps.answer_row_multiplier(nT + k);
    out.status = Status::Solved;
    return out;
  }

  AgentQpOutcome finish(qpOASES::returnValue rv, int iterations) {
    AgentQpOutcome out;
    out.qpoases_code = static_cast<int>(rv);
    out.iterations = iterations;
    out.status = to_status(rv, qp);
    if (out.status == Status::Solved) store_solution();
    return out;
  }

  AgentQpOutcome init(const Vector& g_z, const double* x_guess, const double* y_guess) {
    set_gradient(g_z);
    return init_prepared(x_guess, y_guess);
  }

  AgentQpOutcome init_prepared(const double* x_guess, const double* y_guess) {
    const bool guessed = x_guess != nullptr;
    return init_guessed(x_guess, y_guess, guessed ? &guessed_bounds : nullptr, guessed ? &guessed_rows : nullptr);
  }

  AgentQpOutcome init_guessed(const double* x_guess, const double* y_guess, const qpOASES::Bounds* bounds,
                              const qpOASES::Constraints* rows) {
    qpOASES::int_t nwsr = options.init_max_iterations;  // in/out: reset before every call
    kept = false;  // any init replaces the working set a Hessian change kept
    matrices_changed = false;
    const qpOASES::returnValue rv = qp.init(H_qp.get(), g.data(), E_qp.get(), lb.data(), ub.data(), lbA.data(),
                                            ubA.data(), nwsr, nullptr, x_guess, y_guess, bounds, rows);
    return finish(rv, static_cast<int>(nwsr));
  }

  void change_state_hessians(const AgentModel& a, const std::vector<Matrix>& state_hessians) {
    if (static_cast<int>(state_hessians.size()) != T)
      throw InvalidInputError("agent_qp.state_hessians", "need one per step t = 1..T");
    keep_working_set();
    if (options.form == AgentQpForm::Sparse)
      build_sparse(a, state_hessians);
    else
      update_condensed(state_hessians);  // empties the maps (they came from the old Hessian)
    Hx = state_hessians;
  }

  // The last solution's working set, qpOASES's or a map's, as the guess of the next init.
  void keep_working_set() {
    if (kept) return;  // an earlier change's guess, not solved since
    if (options.form == AgentQpForm::Condensed && has_last_key) {
      keep_last_key();
    } else if (qp.isSolved() == qpOASES::BT_TRUE) {
      qp.getBounds(kept_bounds);
      qp.getConstraints(kept_rows);
      kept_primal = w;
      kept = true;
    }
  }

  // The last solution's working set and primal as the guess of the next init.
  void keep_last_key() {
    kept_bounds.init(nV);
    kept_rows.init(nC);
    for (int i = 0; i < nV; ++i) kept_bounds.setupBound(i, to_subject_to(last_key[i]));
    for (int r = 0; r < nC; ++r) kept_rows.setupConstraint(r, to_subject_to(last_key[nV + r]));
    kept_primal = w;
    kept = true;
  }

  static qpOASES::SubjectToStatus to_subject_to(signed char k) {
    return k < 0 ? qpOASES::ST_LOWER : (k > 0 ? qpOASES::ST_UPPER : qpOASES::ST_INACTIVE);
  }

  AgentQpOutcome from_kept_working_set(const Vector& g_z) {
    set_gradient(g_z);
    AgentQpOutcome out = init_guessed(kept_primal.data(), nullptr, &kept_bounds, &kept_rows);
    if (out.status == Status::Solved) return out;
    // qpOASES cannot always start from a guessed working set (it can be infeasible for the
    // auxiliary QP): start afresh, and say so.
    AgentQpOutcome fresh = init_prepared(nullptr, nullptr);
    fresh.iterations += out.iterations;
    fresh.fell_back = true;
    return fresh;
  }

  AgentQpOutcome hotstart(const Vector& g_z) {
    set_gradient(g_z);
    qpOASES::int_t nwsr = options.hotstart_max_iterations;
    const qpOASES::returnValue rv =
        qp.hotstart(g.data(), lb.data(), ub.data(), lbA.data(), ubA.data(), nwsr, nullptr);
    AgentQpOutcome out = finish(rv, static_cast<int>(nwsr));
    if (out.status == Status::Solved) return out;
    // A failed hotstart leaves qpOASES mid-homotopy: start afresh, and say so.
    AgentQpOutcome fresh = init_prepared(nullptr, nullptr);
    fresh.iterations += out.iterations;
    fresh.fell_back = true;
    return fresh;
  }

  AgentQpOutcome warm(const Vector& g_z, const RiccatiSolution& guess) {
    if (guess.inputs.cols() != T || guess.states.cols() != T + 1 || guess.costates.cols() != T)
      throw InvalidInputError("agent_qp.guess", "Riccati solution has the wrong horizon");
    warm_dual.setZero();
    for (int t = 0; t < T; ++t) {
      if (options.form == AgentQpForm::Condensed) {
        warm_primal.segment(t * m, m) = guess.inputs.col(t);
        continue;
      }
      warm_primal.segment(u_index(t), m) = guess.inputs.col(t);
      warm_primal.segment(x_index(t + 1), n) = guess.states.col(t + 1);
      warm_dual.segment(nV + t * n, n) = guess.costates.col(t);  // row block t holds x_t+1
    }
    AgentQpOutcome out = init(g_z, warm_primal.data(), warm_dual.data());
    if (out.status == Status::Solved) return out;
    // qpOASES's homotopy from a guess can fail where its own start succeeds (an agent at its
    // velocity box with large gradients): start afresh, and say so.
    AgentQpOutcome fresh = init_prepared(nullptr, nullptr);
    fresh.iterations += out.iterations;
    fresh.fell_back = true;
    return fresh;
  }
};

AgentQp::AgentQp(const AgentModel& agent, int horizon, const std::vector<Matrix>& state_hessians,
                 const AgentQpOptions& options, const AgentQp* twin, const std::vector<int>& obstacle_steps)
    : impl_(std::make_unique<Impl>(agent, horizon, state_hessians, options,
                                   twin != nullptr ? twin->impl_.get() : nullptr, obstacle_steps)) {}
AgentQp::~AgentQp() = default;
AgentQp::AgentQp(AgentQp&&) noexcept = default;
AgentQp& AgentQp::operator=(AgentQp&&) noexcept = default;

int AgentQp::num_variables() const { return impl_->nz; }
int AgentQp::num_constraints() const { return impl_->nC; }
bool AgentQp::is_initialized() const { return impl_->qp.isInitialised() == qpOASES::BT_TRUE; }

AgentQpOutcome AgentQp::solve_cold(const Vector& g) { return impl_->init(g, nullptr, nullptr); }

AgentQpOutcome AgentQp::solve_hot(const Vector& g) {
  if (impl_->matrices_changed && impl_->kept) return impl_->from_kept_working_set(g);
  if (!is_initialized() || !impl_->qp.isSolved() || impl_->matrices_changed) return impl_->init(g, nullptr, nullptr);
  return impl_->hotstart(g);
}

AgentQpOutcome AgentQp::solve_warm(const Vector& g, const RiccatiSolution& guess) { return impl_->warm(g, guess); }

void AgentQp::set_gradient_model(const Matrix& h0, const Matrix& P) { impl_->set_gradient_model(h0, P); }
void AgentQp::update_parameters(const Vector& x0, const Matrix& h0) { impl_->update_parameters(x0, h0); }
AgentQpOutcome AgentQp::solve_by_working_set(const Eigen::Ref<const Vector>& s) {
  return impl_->by_working_set(s, impl_->map_states, impl_->map_inputs);
}
AgentQpOutcome AgentQp::solve_by_working_set(const Eigen::Ref<const Vector>& s, Matrix& states, Matrix& inputs) {
  return impl_->by_working_set(s, states, inputs);
}
bool AgentQp::has_working_set() const { return impl_->has_model; }
int AgentQp::working_set_maps() const { return impl_->maps.size(); }

void AgentQp::change_state_hessians(const AgentModel& agent, const std::vector<Matrix>& state_hessians) {
  impl_->change_state_hessians(agent, state_hessians);
}
bool AgentQp::has_kept_working_set() const { return impl_->kept; }
int AgentQp::num_obstacle_rows() const { return impl_->nO; }
void AgentQp::set_obstacle_rows(const Matrix& normals, const Vector& offsets) {
  impl_->set_obstacle_rows(normals, offsets);
}
const Vector& AgentQp::obstacle_multipliers() const { return impl_->obstacle_lambda; }
AgentQpOutcome AgentQp::solve_from_kept_working_set(const Vector& g) { return impl_->from_kept_working_set(g); }

const Vector& AgentQp::primal() const { return impl_->solution(); }

Vector AgentQp::dual() const {
  Vector y(impl_->nV + impl_->nC);
  impl_->qp.getDualSolution(y.data());
  return y;
}

void AgentQp::unpack(Matrix& states, Matrix& inputs) const {
  Impl& d = *impl_;
  d.solution();
  states.resize(d.n, d.T + 1);
  inputs.resize(d.m, d.T);
  states.col(0) = d.agent.x0;
  for (int t = 0; t < d.T; ++t) {
    inputs.col(t) = d.z.segment(d.u_index(t), d.m);
    states.col(t + 1) = d.z.segment(d.x_index(t + 1), d.n);
  }
}

std::string qpoases_message(int code) {
  return qpOASES::MessageHandling::getErrorCodeMessage(static_cast<qpOASES::returnValue>(code));
}

}  // namespace turboadmm
