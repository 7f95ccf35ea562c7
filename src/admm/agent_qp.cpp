#include "turboadmm/admm/agent_qp.hpp"

#include <cmath>
#include <qpOASES.hpp>

#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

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

qpOASES::Options quiet_options() {
  qpOASES::Options o;
  o.printLevel = qpOASES::PL_NONE;
  o.enableEqualities = qpOASES::BT_TRUE;  // dynamics rows stay in the working set
  return o;
}

}  // namespace

struct AgentQp::Impl {
  int n, m, T, nV, nC;
  AgentQpOptions options;
  // qpOASES keeps pointers to H and E (shallow copies): they live here, never reallocated.
  RowMajorMatrix H, E;
  Vector lb, ub, e, g;
  Vector z;  // last primal solution
  Vector x0;
  qpOASES::QProblem qp;
  qpOASES::Bounds guessed_bounds;
  qpOASES::Constraints guessed_rows;
  Vector warm_primal, warm_dual;

  Impl(const AgentModel& a, int horizon, const std::vector<Matrix>& state_hessians, const AgentQpOptions& o)
      : n(a.state_dim()), m(a.input_dim()), T(horizon), nV(horizon * (n + m)), nC(horizon * n), options(o),
        qp(nV, nC), guessed_bounds(nV), guessed_rows(nC) {
    if (static_cast<int>(state_hessians.size()) != T)
      throw InvalidInputError("agent_qp.state_hessians", "need one per step t = 1..T");
    build(a, state_hessians);
    x0 = a.x0;
    qp.setOptions(quiet_options());  // sets qpOASES's global print level: call outside parallel regions
    guessed_bounds.setupAllFree();
    guessed_rows.setupAllLower();  // the dynamics equalities: active
    warm_primal.setZero(nV);
    warm_dual.setZero(nV + nC);
    z.setZero(nV);
  }

  int u_index(int t) const { return t * (n + m); }      // u_t, t = 0..T−1
  int x_index(int t) const { return (t - 1) * (n + m) + m; }  // x_t, t = 1..T

  void build(const AgentModel& a, const std::vector<Matrix>& state_hessians) {
    H.setZero(nV, nV);
    E.setZero(nC, nV);
    lb.resize(nV);
    ub.resize(nV);
    e.setZero(nC);
    g.setZero(nV);
    for (int t = 0; t < T; ++t) {
      const int iu = u_index(t), ix = x_index(t + 1);
      H.block(iu, iu, m, m) = a.R;
      H.block(ix, ix, n, n) = state_hessians[t];
      for (int k = 0; k < m; ++k) {
        lb[iu + k] = to_qpoases_bound(a.u_min[k]);
        ub[iu + k] = to_qpoases_bound(a.u_max[k]);
      }
      for (int k = 0; k < n; ++k) {
        lb[ix + k] = to_qpoases_bound(a.x_min[k]);
        ub[ix + k] = to_qpoases_bound(a.x_max[k]);
      }
      // Row block t: x_t+1 − A x_t − B u_t = (A x0 at t = 0, else 0).
      const int row = t * n;
      E.block(row, ix, n, n).setIdentity();
      E.block(row, iu, n, m) = -a.B;
      if (t == 0)
        e.segment(row, n) = a.A * a.x0;
      else
        E.block(row, x_index(t), n, n) = -a.A;
    }
  }

  AgentQpOutcome finish(qpOASES::returnValue rv, int iterations) {
    AgentQpOutcome out;
    out.qpoases_code = static_cast<int>(rv);
    out.iterations = iterations;
    out.status = to_status(rv, qp);
    if (out.status == Status::Solved) qp.getPrimalSolution(z.data());
    return out;
  }

  AgentQpOutcome init(const Vector& g_new, const double* x_guess, const double* y_guess) {
    g = g_new;
    qpOASES::int_t nwsr = options.init_max_iterations;  // in/out: reset before every call
    const bool guessed = x_guess != nullptr;
    const qpOASES::returnValue rv =
        qp.init(H.data(), g.data(), E.data(), lb.data(), ub.data(), e.data(), e.data(), nwsr, nullptr, x_guess,
                y_guess, guessed ? &guessed_bounds : nullptr, guessed ? &guessed_rows : nullptr);
    return finish(rv, static_cast<int>(nwsr));
  }

  AgentQpOutcome hotstart(const Vector& g_new) {
    g = g_new;
    qpOASES::int_t nwsr = options.hotstart_max_iterations;
    const qpOASES::returnValue rv = qp.hotstart(g.data(), lb.data(), ub.data(), e.data(), e.data(), nwsr, nullptr);
    AgentQpOutcome out = finish(rv, static_cast<int>(nwsr));
    if (out.status == Status::Solved) return out;
    // A failed hotstart leaves qpOASES mid-homotopy: start afresh, and say so.
    AgentQpOutcome fresh = init(g_new, nullptr, nullptr);
    fresh.iterations += out.iterations;
    fresh.fell_back = true;
    return fresh;
  }
};

AgentQp::AgentQp(const AgentModel& agent, int horizon, const std::vector<Matrix>& state_hessians,
                 const AgentQpOptions& options)
    : impl_(std::make_unique<Impl>(agent, horizon, state_hessians, options)) {}
AgentQp::~AgentQp() = default;
AgentQp::AgentQp(AgentQp&&) noexcept = default;
AgentQp& AgentQp::operator=(AgentQp&&) noexcept = default;

int AgentQp::num_variables() const { return impl_->nV; }
int AgentQp::num_constraints() const { return impl_->nC; }
bool AgentQp::is_initialized() const { return impl_->qp.isInitialised() == qpOASES::BT_TRUE; }

AgentQpOutcome AgentQp::solve_cold(const Vector& g) { return impl_->init(g, nullptr, nullptr); }

AgentQpOutcome AgentQp::solve_hot(const Vector& g) {
  if (!is_initialized() || !impl_->qp.isSolved()) return impl_->init(g, nullptr, nullptr);
  return impl_->hotstart(g);
}

AgentQpOutcome AgentQp::solve_warm(const Vector& g, const RiccatiSolution& guess) {
  Impl& d = *impl_;
  if (guess.inputs.cols() != d.T || guess.states.cols() != d.T + 1 || guess.costates.cols() != d.T)
    throw InvalidInputError("agent_qp.guess", "Riccati solution has the wrong horizon");
  for (int t = 0; t < d.T; ++t) {
    d.warm_primal.segment(d.u_index(t), d.m) = guess.inputs.col(t);
    d.warm_primal.segment(d.x_index(t + 1), d.n) = guess.states.col(t + 1);
    d.warm_dual.segment(d.nV + t * d.n, d.n) = guess.costates.col(t);  // row block t holds x_t+1
  }
  d.warm_dual.head(d.nV).setZero();
  return d.init(g, d.warm_primal.data(), d.warm_dual.data());
}

const Vector& AgentQp::primal() const { return impl_->z; }

Vector AgentQp::dual() const {
  Vector y(impl_->nV + impl_->nC);
  impl_->qp.getDualSolution(y.data());
  return y;
}

void AgentQp::unpack(Matrix& states, Matrix& inputs) const {
  const Impl& d = *impl_;
  states.resize(d.n, d.T + 1);
  inputs.resize(d.m, d.T);
  for (int t = 0; t < d.T; ++t) {
    inputs.col(t) = d.z.segment(d.u_index(t), d.m);
    states.col(t + 1) = d.z.segment(d.x_index(t + 1), d.n);
  }
  states.col(0) = d.x0;
}

std::string qpoases_message(int code) {
  return qpOASES::MessageHandling::getErrorCodeMessage(static_cast<qpOASES::returnValue>(code));
}

}  // namespace turboadmm
