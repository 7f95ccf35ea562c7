#include "turboadmm/backends/centralized/piqp_backend.hpp"

#include <cmath>
#include <piqp/piqp.hpp>

#include "backends/centralized/centralized_backend.hpp"
#include "common/stopwatch.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

Status map_status(piqp::Status status) {
  switch (status) {
    case piqp::Status::PIQP_SOLVED: return Status::Solved;
    case piqp::Status::PIQP_MAX_ITER_REACHED: return Status::MaxIterations;
    case piqp::Status::PIQP_PRIMAL_INFEASIBLE: return Status::PrimalInfeasible;
    case piqp::Status::PIQP_DUAL_INFEASIBLE: return Status::DualInfeasible;
    case piqp::Status::PIQP_INVALID_SETTINGS: return Status::InvalidInput;
    default: return Status::NumericalFailure;
  }
}

// The QP's rows split into equalities (l = u: the dynamics) and the rest (pair rows).
struct SplitRows {
  std::vector<int> eq, in;
  SparseMatrix A, G;
  Vector b, h_l, h_u;
};

SplitRows split_rows(const SparseQP& qp) {
  SplitRows r;
  for (int k = 0; k < qp.num_rows(); ++k) (qp.row_lower(k) == qp.row_upper(k) ? r.eq : r.in).push_back(k);
  r.A = detail::select_rows(qp.A, r.eq);
  r.G = detail::select_rows(qp.A, r.in);
  r.b = qp.row_lower(r.eq);
  r.h_l = qp.row_lower(r.in);
  r.h_u = qp.row_upper(r.in);
  return r;
}

}  // namespace

void PiqpSettings::validate() const {
  if (!(eps_abs > 0.0) || !std::isfinite(eps_abs)) throw InvalidInputError("piqp.eps_abs", "must be finite and > 0");
  if (!(eps_rel >= 0.0) || !std::isfinite(eps_rel)) throw InvalidInputError("piqp.eps_rel", "must be finite and >= 0");
  if (max_iterations < 1) throw InvalidInputError("piqp.max_iterations", "must be >= 1");
}

struct PiqpBackend::Impl {
  std::unique_ptr<CentralizedQpBuilder> builder;
  std::unique_ptr<piqp::SparseSolver<double, int>> solver;
  SparseMatrix P_upper;
};

PiqpBackend::PiqpBackend(PiqpSettings settings) : settings_(settings), impl_(std::make_unique<Impl>()) {
  settings_.validate();
}

PiqpBackend::~PiqpBackend() = default;

void PiqpBackend::setup(const Problem& problem) {
  impl_->builder = std::make_unique<CentralizedQpBuilder>(problem);
  impl_->solver.reset();
  impl_->P_upper = impl_->builder->qp().P.triangularView<Eigen::Upper>();
}

QpSolveResult PiqpBackend::solve(const Linearization& linearization, const Trajectory& /*linearization_point*/) {
  if (!impl_->builder) throw InvalidInputError("piqp", "solve() called before setup()");
  const detail::Stopwatch t0;
  const SparseQP& qp = impl_->builder->update(linearization);
  if (impl_->P_upper.rows() != qp.num_variables()) impl_->P_upper = qp.P.triangularView<Eigen::Upper>();  // slacks
  const SplitRows rows = split_rows(qp);
  QpSolveResult result;
  // Interior point: no warm start to gain, and a new G each SQP iteration. setup() redoes
  // the (cheap) symbolic analysis; update() with the same pattern would too.
  impl_->solver = std::make_unique<piqp::SparseSolver<double, int>>();
  auto& s = impl_->solver->settings();
  s.eps_abs = settings_.eps_abs;
  s.eps_rel = settings_.eps_rel;
  s.max_iter = settings_.max_iterations;
  s.verbose = false;
  impl_->solver->setup(impl_->P_upper, qp.q, rows.A, rows.b, rows.G, rows.h_l, rows.h_u, qp.var_lower,
                       qp.var_upper);
  result.info.setup_time_s = t0.seconds();

  const detail::Stopwatch t1;
  const piqp::Status status = impl_->solver->solve();
  result.info.solve_time_s = t1.seconds();
  const auto& res = impl_->solver->result();
  result.info.status = map_status(status);
  result.info.solver_status = piqp::status_to_string(status);
  result.info.iterations = res.info.iter;
  result.info.primal_residual = res.info.primal_res;
  result.info.dual_residual = res.info.dual_res;

  // PIQP: P z + c + Aᵀy + Gᵀ(z_u − z_l) + (z_bu − z_bl) = 0 with z_l, z_u, z_bl, z_bu ≥ 0;
  // kkt.hpp's (OSQP's) convention has one multiplier per row, positive at the upper side.
  Vector row_duals(qp.num_rows());
  for (std::size_t k = 0; k < rows.eq.size(); ++k) row_duals(rows.eq[k]) = res.y(k);
  for (std::size_t k = 0; k < rows.in.size(); ++k) row_duals(rows.in[k]) = res.z_u(k) - res.z_l(k);
  const Vector bound_duals = res.z_bu - res.z_bl;
  detail::fill_solution(*impl_->builder, res.x, row_duals, bound_duals, result);
  return result;
}

}  // namespace turboadmm
