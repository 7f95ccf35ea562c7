#include "turboadmm/backends/centralized/osqp_backend.hpp"

#include <osqp.h>

#include <cmath>
#include <string>

#include "backends/centralized/centralized_backend.hpp"
#include "common/stopwatch.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

Status map_status(OSQPInt status) {
  switch (status) {
    case OSQP_SOLVED: return Status::Solved;
    case OSQP_SOLVED_INACCURATE: return Status::Inaccurate;
    case OSQP_PRIMAL_INFEASIBLE:
    case OSQP_PRIMAL_INFEASIBLE_INACCURATE: return Status::PrimalInfeasible;
    case OSQP_DUAL_INFEASIBLE:
    case OSQP_DUAL_INFEASIBLE_INACCURATE: return Status::DualInfeasible;
    case OSQP_MAX_ITER_REACHED: return Status::MaxIterations;
    case OSQP_TIME_LIMIT_REACHED: return Status::TimeLimit;
    case OSQP_NON_CVX: return Status::InvalidInput;
    default: return Status::NumericalFailure;
  }
}

// CSC arrays in OSQP's index type; `matrix()` views them without copying.
struct OsqpCsc {
  std::vector<OSQPInt> p, i;
  std::vector<OSQPFloat> x;
  OSQPCscMatrix csc{};

  explicit OsqpCsc(const SparseMatrix& M)
      : p(M.outerIndexPtr(), M.outerIndexPtr() + M.outerSize() + 1),
        i(M.innerIndexPtr(), M.innerIndexPtr() + M.nonZeros()),
        x(M.valuePtr(), M.valuePtr() + M.nonZeros()) {
    OSQPCscMatrix_set_data(&csc, M.rows(), M.cols(), M.nonZeros(), x.data(), i.data(), p.data());
  }
};

}  // namespace

void OsqpSettings::validate() const {
  if (!(eps_abs >= 0.0) || !(eps_rel >= 0.0) || eps_abs + eps_rel <= 0.0 || !std::isfinite(eps_abs + eps_rel))
    throw InvalidInputError("osqp.eps_abs", "eps_abs and eps_rel must be finite and >= 0, not both 0");
  if (!(rho > 0.0) || !std::isfinite(rho)) throw InvalidInputError("osqp.rho", "must be finite and > 0");
  if (max_iterations < 1) throw InvalidInputError("osqp.max_iterations", "must be >= 1");
  if (!(time_limit_s >= 0.0) || !std::isfinite(time_limit_s))
    throw InvalidInputError("osqp.time_limit_s", "must be finite and >= 0 (0: none)");
  if (polish_refine_iterations < 0) throw InvalidInputError("osqp.polish_refine_iterations", "must be >= 0");
  if (check_termination < 1) throw InvalidInputError("osqp.check_termination", "must be >= 1");
  if (!(collision_margin >= 0.0) || !std::isfinite(collision_margin))
    throw InvalidInputError("osqp.collision_margin", "must be finite and >= 0");
}

struct OsqpBackend::Impl {
  const Problem* problem = nullptr;
  std::unique_ptr<CentralizedQpBuilder> builder;
  SparseMatrix P_upper;
  int revision = 0;  // of the builder's structure the solver was set up for
  OSQPSolver* solver = nullptr;
  OSQPSettings osqp_settings{};

  ~Impl() { release(); }
  void release() {
    if (solver) osqp_cleanup(solver);
    solver = nullptr;
  }
};

OsqpBackend::OsqpBackend(OsqpSettings settings) : settings_(settings), impl_(std::make_unique<Impl>()) {
  settings_.validate();
  OSQPSettings& s = impl_->osqp_settings;
  osqp_set_default_settings(&s);
  s.verbose = 0;
  s.eps_abs = settings_.eps_abs;
  s.eps_rel = settings_.eps_rel;
  s.rho = settings_.rho;
  s.adaptive_rho = settings_.adaptive_rho ? 1 : 0;
  s.polishing = settings_.polish ? 1 : 0;
  s.polish_refine_iter = settings_.polish_refine_iterations;
  s.max_iter = settings_.max_iterations;
  s.time_limit = settings_.time_limit_s > 0.0 ? settings_.time_limit_s : OSQP_TIME_LIMIT;  // OSQP rejects 0
  s.warm_starting = settings_.warm_start ? 1 : 0;
  s.check_termination = settings_.check_termination;
}

OsqpBackend::~OsqpBackend() = default;

void OsqpBackend::setup(const Problem& problem) {
  impl_->release();
  impl_->problem = &problem;
  impl_->builder = std::make_unique<CentralizedQpBuilder>(problem, settings_.collision_margin);
  impl_->P_upper = impl_->builder->qp().P.triangularView<Eigen::Upper>();
  impl_->P_upper.makeCompressed();
  impl_->revision = impl_->builder->revision();
}

QpSolveResult OsqpBackend::solve(const Linearization& linearization, const Trajectory& /*linearization_point*/) {
  if (!impl_->builder) throw InvalidInputError("osqp", "solve() called before setup()");
  const detail::Stopwatch t0;
  const SparseQP& qp = impl_->builder->update(linearization);
  if (impl_->builder->revision() != impl_->revision) {  // slacks added or removed: new sizes
    impl_->release();
    impl_->P_upper = qp.P.triangularView<Eigen::Upper>();
    impl_->P_upper.makeCompressed();
    impl_->revision = impl_->builder->revision();
  }
  const auto stacked = detail::stack_variable_bounds(qp, OSQP_INFTY);
  OsqpCsc A(stacked.A);

  QpSolveResult result;
  OSQPInt error = 0;
  if (!impl_->solver) {
    OsqpCsc P(impl_->P_upper);
    error = osqp_setup(&impl_->solver, &P.csc, qp.q.data(), &A.csc, stacked.lower.data(), stacked.upper.data(),
                       stacked.A.rows(), stacked.A.cols(), &impl_->osqp_settings);
  } else {
    // Same pattern, new pair-row values (and elastic weight in q): OSQP refactors and keeps
    // the previous iterate.
    error = osqp_update_data_mat(impl_->solver, nullptr, nullptr, 0, A.x.data(), nullptr, A.x.size());
    if (!error)
      error = osqp_update_data_vec(impl_->solver, qp.q.data(), stacked.lower.data(), stacked.upper.data());
    if (!error && !settings_.warm_start) osqp_cold_start(impl_->solver);
  }
  result.info.setup_time_s = t0.seconds();
  if (error) {
    impl_->release();
    result.info.status = error == OSQP_NONCVX_ERROR ? Status::InvalidInput : Status::NumericalFailure;
    result.info.solver_status = std::string("setup error: ") + osqp_error_message(error);
    return result;
  }

  const detail::Stopwatch t1;
  osqp_solve(impl_->solver);
  result.info.solve_time_s = t1.seconds();
  const OSQPInfo& info = *impl_->solver->info;
  result.info.status = map_status(info.status_val);
  result.info.solver_status = info.status;
  if (settings_.polish) {
    result.info.solver_status += info.status_polish == OSQP_POLISH_SUCCESS ? " (polished)" : " (polish failed)";
  }
  result.info.iterations = info.iter;
  result.info.primal_residual = info.prim_res;
  result.info.dual_residual = info.dual_res;

  const int n = qp.num_variables();
  const Vector z = Eigen::Map<const Vector>(impl_->solver->solution->x, n);
  const Vector y = Eigen::Map<const Vector>(impl_->solver->solution->y, stacked.A.rows());
  Vector row_duals, bound_duals;
  detail::split_multipliers(stacked, y, n, row_duals, bound_duals);
  detail::fill_solution(*impl_->builder, z, row_duals, bound_duals, result);
  return result;
}

}  // namespace turboadmm
