#include "turboadmm/backends/centralized/qpoases_backend.hpp"

#include <cmath>
#include <qpOASES.hpp>

#include "backends/centralized/centralized_backend.hpp"
#include "common/stopwatch.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Vector clamp_infinite(const Vector& v) {  // qpOASES reads |bound| ≥ INFTY as "no bound"
  return v.cwiseMax(-qpOASES::INFTY).cwiseMin(qpOASES::INFTY);
}

Status map_status(qpOASES::returnValue rv, const qpOASES::SQProblem& qp) {
  if (rv == qpOASES::SUCCESSFUL_RETURN) return Status::Solved;
  if (rv == qpOASES::RET_MAX_NWSR_REACHED) return Status::MaxIterations;
  if (qp.isInfeasible()) return Status::PrimalInfeasible;
  if (qp.isUnbounded()) return Status::DualInfeasible;
  return Status::NumericalFailure;
}

}  // namespace

void QpoasesSettings::validate() const {
  if (max_variables < 1) throw InvalidInputError("qpoases.max_variables", "must be >= 1");
  if (max_working_set_changes < 0) throw InvalidInputError("qpoases.max_working_set_changes", "must be >= 0");
}

struct QpoasesBackend::Impl {
  std::unique_ptr<CentralizedQpBuilder> builder;
  std::unique_ptr<qpOASES::SQProblem> qp;
  RowMajorMatrix H, A;  // dense copies; qpOASES reads them during each call
  Vector lb, ub, lbA, ubA;
  int revision = 0;  // of the builder's structure `qp` was made for

  void prepare(const SparseQP& qp);
};

// Dense data and a fresh SQProblem for the builder's current structure.
void QpoasesBackend::Impl::prepare(const SparseQP& data) {
  H = RowMajorMatrix(data.P);
  lb = clamp_infinite(data.var_lower);
  ub = clamp_infinite(data.var_upper);
  lbA = clamp_infinite(data.row_lower);
  ubA = clamp_infinite(data.row_upper);
  qp = std::make_unique<qpOASES::SQProblem>(data.num_variables(), data.num_rows());
  qpOASES::Options options;
  options.printLevel = qpOASES::PL_NONE;  // qpOASES's global message handler: set once, here
  options.enableEqualities = qpOASES::BT_TRUE;
  // Elastic rows: a slack and its pair row enter and leave the working set together, and
  // qpOASES's cheap linear-independence test then misjudges (init failed on a swap in a
  // narrow corridor, measured); the full test fixes it at little cost.
  if (builder->layout().is_elastic()) options.enableFullLITests = qpOASES::BT_TRUE;
  qp->setOptions(options);
  revision = builder->revision();
}

QpoasesBackend::QpoasesBackend(QpoasesSettings settings) : settings_(settings), impl_(std::make_unique<Impl>()) {
  settings_.validate();
}

QpoasesBackend::~QpoasesBackend() = default;

void QpoasesBackend::setup(const Problem& problem) {
  auto builder = std::make_unique<CentralizedQpBuilder>(problem);
  const int n = builder->qp().num_variables();
  if (n > settings_.max_variables)
    throw InvalidInputError("qpoases.max_variables", "the centralized QP has " + std::to_string(n) +
                                                         " variables, more than the dense qpOASES limit " +
                                                         std::to_string(settings_.max_variables));
  impl_->builder = std::move(builder);
  impl_->prepare(impl_->builder->qp());
}

QpSolveResult QpoasesBackend::solve(const Linearization& linearization, const Trajectory& /*linearization_point*/) {
  if (!impl_->builder) throw InvalidInputError("qpoases", "solve() called before setup()");
  const detail::Stopwatch t0;
  const SparseQP& qp = impl_->builder->update(linearization);
  // Slacks added or removed: new sizes. (max_variables bounds the agent variables, checked
  // at setup; the elastic form adds one slack per pair row on top.)
  if (impl_->builder->revision() != impl_->revision) impl_->prepare(qp);
  impl_->A = RowMajorMatrix(qp.A);
  impl_->lbA = clamp_infinite(qp.row_lower);  // obstacle rows' bounds move with the linearization
  QpSolveResult result;
  result.info.setup_time_s = t0.seconds();
  const detail::Stopwatch t1;
  const int n = qp.num_variables(), m = qp.num_rows();
  qpOASES::int_t nwsr = settings_.max_working_set_changes > 0 ? settings_.max_working_set_changes : 5 * (n + m);
  Impl& d = *impl_;
  // First SQP iteration: init(); later ones: hotstart with the new pair rows from the
  // previous working set (SQProblem allows a new A).
  const qpOASES::returnValue rv =
      d.qp->isSolved() == qpOASES::BT_TRUE
          ? d.qp->hotstart(d.H.data(), qp.q.data(), d.A.data(), d.lb.data(), d.ub.data(), d.lbA.data(), d.ubA.data(),
                           nwsr)
          : d.qp->init(d.H.data(), qp.q.data(), d.A.data(), d.lb.data(), d.ub.data(), d.lbA.data(), d.ubA.data(),
                       nwsr);
  result.info.solve_time_s = t1.seconds();
  result.info.status = map_status(rv, *d.qp);
  result.info.solver_status = qpOASES::MessageHandling::getErrorCodeMessage(rv);
  result.info.iterations = nwsr;
  if (result.info.status != Status::Solved) return result;
  Vector z(n), y(n + m);
  d.qp->getPrimalSolution(z.data());
  d.qp->getDualSolution(y.data());
  // qpOASES: H z + g = y_bounds + Aᵀ y_rows (positive at an active lower side); kkt.hpp:
  // P z + q + Aᵀ y + bound_duals = 0 (positive at an active upper side).
  const Vector row_duals = -y.tail(m), bound_duals = -y.head(n);
  detail::fill_solution(*d.builder, z, row_duals, bound_duals, result);
  return result;
}

}  // namespace turboadmm
