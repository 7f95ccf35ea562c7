#include "turboadmm/backends/centralized/proxqp_backend.hpp"

#include <cmath>
#include <optional>
#include <proxsuite/proxqp/sparse/sparse.hpp>

#include "backends/centralized/centralized_backend.hpp"
#include "common/stopwatch.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

namespace pq = proxsuite::proxqp;
constexpr double kProxInfinity = 1e20;

Status map_status(pq::QPSolverOutput status) {
  switch (status) {
    case pq::QPSolverOutput::PROXQP_SOLVED: return Status::Solved;
    case pq::QPSolverOutput::PROXQP_MAX_ITER_REACHED: return Status::MaxIterations;
    case pq::QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE:
    case pq::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: return Status::PrimalInfeasible;
    case pq::QPSolverOutput::PROXQP_DUAL_INFEASIBLE: return Status::DualInfeasible;
    default: return Status::NumericalFailure;
  }
}

const char* status_text(pq::QPSolverOutput status) {
  switch (status) {
    case pq::QPSolverOutput::PROXQP_SOLVED: return "PROXQP_SOLVED";
    case pq::QPSolverOutput::PROXQP_MAX_ITER_REACHED: return "PROXQP_MAX_ITER_REACHED";
    case pq::QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE: return "PROXQP_PRIMAL_INFEASIBLE";
    case pq::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: return "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE";
    case pq::QPSolverOutput::PROXQP_DUAL_INFEASIBLE: return "PROXQP_DUAL_INFEASIBLE";
    case pq::QPSolverOutput::PROXQP_NOT_RUN: return "PROXQP_NOT_RUN";
  }
  return "PROXQP_UNKNOWN";
}

// Rows of the stacked constraints split into ProxQP's equalities (l = u) and inequalities.
struct SplitRows {
  std::vector<int> eq, in;
  SparseMatrix A_eq, C_in;
  Vector b, l, u;
};

SplitRows split_rows(const detail::StackedConstraints& s) {
  SplitRows r;
  for (int k = 0; k < s.A.rows(); ++k) (s.lower(k) == s.upper(k) ? r.eq : r.in).push_back(k);
  r.A_eq = detail::select_rows(s.A, r.eq);
  r.C_in = detail::select_rows(s.A, r.in);
  r.b = s.lower(r.eq);
  r.l = s.lower(r.in);
  r.u = s.upper(r.in);
  return r;
}

}  // namespace

void ProxqpSettings::validate() const {
  if (!(eps_abs > 0.0) || !std::isfinite(eps_abs)) throw InvalidInputError("proxqp.eps_abs", "must be finite and > 0");
  if (!(eps_rel >= 0.0) || !std::isfinite(eps_rel)) throw InvalidInputError("proxqp.eps_rel", "must be finite and >= 0");
  if (max_iterations < 1) throw InvalidInputError("proxqp.max_iterations", "must be >= 1");
}

struct ProxqpBackend::Impl {
  std::unique_ptr<CentralizedQpBuilder> builder;
  std::unique_ptr<pq::sparse::QP<double, int>> qp;
  SparseMatrix P_upper;
  int revision = 0;  // of the builder's structure `qp` was made for
};

ProxqpBackend::ProxqpBackend(ProxqpSettings settings) : settings_(settings), impl_(std::make_unique<Impl>()) {
  settings_.validate();
}

ProxqpBackend::~ProxqpBackend() = default;

void ProxqpBackend::setup(const Problem& problem) {
  impl_->builder = std::make_unique<CentralizedQpBuilder>(problem);
  impl_->qp.reset();
  impl_->P_upper = impl_->builder->qp().P.triangularView<Eigen::Upper>();
  impl_->revision = impl_->builder->revision();
}

QpSolveResult ProxqpBackend::solve(const Linearization& linearization, const Trajectory& /*linearization_point*/) {
  if (!impl_->builder) throw InvalidInputError("proxqp", "solve() called before setup()");
  const detail::Stopwatch t0;
  const SparseQP& qp = impl_->builder->update(linearization);
  if (impl_->builder->revision() != impl_->revision) {  // slacks added or removed: new sizes
    impl_->qp.reset();
    impl_->P_upper = qp.P.triangularView<Eigen::Upper>();
    impl_->revision = impl_->builder->revision();
  }
  const auto stacked = detail::stack_variable_bounds(qp, kProxInfinity);
  const SplitRows rows = split_rows(stacked);
  const int n = qp.num_variables();

  QpSolveResult result;
  const bool first = !impl_->qp;
  if (first) {
    impl_->qp = std::make_unique<pq::sparse::QP<double, int>>(n, static_cast<int>(rows.eq.size()),
                                                              static_cast<int>(rows.in.size()));
    auto& s = impl_->qp->settings;
    s.eps_abs = settings_.eps_abs;
    s.eps_rel = settings_.eps_rel;
    s.max_iter = settings_.max_iterations;
    s.verbose = false;
    s.initial_guess = pq::InitialGuessStatus::EQUALITY_CONSTRAINED_INITIAL_GUESS;
    impl_->qp->init(impl_->P_upper, qp.q, rows.A_eq, rows.b, rows.C_in, rows.l, rows.u);
  } else {
    impl_->qp->settings.initial_guess = settings_.warm_start
                                            ? pq::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT
                                            : pq::InitialGuessStatus::EQUALITY_CONSTRAINED_INITIAL_GUESS;
    impl_->qp->update(std::nullopt, qp.q, std::nullopt, std::nullopt, rows.C_in, rows.l, rows.u);  // q: the weight
  }
  result.info.setup_time_s = t0.seconds();

  const detail::Stopwatch t1;
  impl_->qp->solve();
  result.info.solve_time_s = t1.seconds();
  const auto& info = impl_->qp->results.info;
  result.info.status = map_status(info.status);
  result.info.solver_status = status_text(info.status);
  result.info.iterations = info.iter;
  result.info.primal_residual = info.pri_res;
  result.info.dual_residual = info.dua_res;

  // Back to stacked-row order, then to row and bound duals.
  Vector y(stacked.A.rows());
  for (std::size_t k = 0; k < rows.eq.size(); ++k) y(rows.eq[k]) = impl_->qp->results.y(k);
  for (std::size_t k = 0; k < rows.in.size(); ++k) y(rows.in[k]) = impl_->qp->results.z(k);
  Vector row_duals, bound_duals;
  detail::split_multipliers(stacked, y, n, row_duals, bound_duals);
  detail::fill_solution(*impl_->builder, impl_->qp->results.x, row_duals, bound_duals, result);
  return result;
}

}  // namespace turboadmm
