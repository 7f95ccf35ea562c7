#include "turboadmm/backends/centralized/mosek_backend.hpp"

#include <cmath>
#include <cstdlib>
#include <vector>

#include "backends/centralized/centralized_backend.hpp"
#include "common/stopwatch.hpp"
#include "backends/centralized/mosek_api.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/backends/centralized/kkt.hpp"

namespace turboadmm {

namespace {

std::string library_path(const std::string& configured) {
  if (!configured.empty()) return configured;
  if (const char* env = std::getenv("TURBOADMM_MOSEK_LIBRARY"); env && *env) return env;
#ifdef TURBOADMM_MOSEK_WHEEL_LIBRARY
  return TURBOADMM_MOSEK_WHEEL_LIBRARY;
#else
  return "libmosek64.so";
#endif
}

// MOSEK bound keys from (possibly infinite) lower/upper values; ignored sides get 0.
struct Bounds {
  std::vector<int> key;
  std::vector<double> lower, upper;
};

Bounds bounds_of(const Vector& lo, const Vector& up) {
  Bounds b;
  const Eigen::Index n = lo.size();
  b.key.resize(n), b.lower.assign(n, 0.0), b.upper.assign(n, 0.0);
  for (Eigen::Index k = 0; k < n; ++k) {
    const bool has_lo = std::isfinite(lo(k)), has_up = std::isfinite(up(k));
    if (has_lo) b.lower[k] = lo(k);
    if (has_up) b.upper[k] = up(k);
    b.key[k] = has_lo && has_up ? (lo(k) == up(k) ? mosek::kBoundFixed : mosek::kBoundRanged)
               : has_lo         ? mosek::kBoundLower
               : has_up         ? mosek::kBoundUpper
                                : mosek::kBoundFree;
  }
  return b;
}

// Coordinate lists of a sparse matrix; `lower_only` keeps row ≥ col (MOSEK's Q convention).
struct Triplets {
  std::vector<mosek::Int> row, col;
  std::vector<double> value;
};

Triplets triplets_of(const SparseMatrix& M, bool lower_only) {
  Triplets t;
  for (int c = 0; c < M.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(M, c); it; ++it) {
      if (lower_only && it.row() < c) continue;
      t.row.push_back(it.row()), t.col.push_back(c), t.value.push_back(it.value());
    }
  return t;
}

Status map_solution_status(int solsta, mosek::Res trm) {
  if (solsta == mosek::kSolStaOptimal) return Status::Solved;
  if (solsta == mosek::kSolStaPrimInfeasCer) return Status::PrimalInfeasible;
  if (solsta == mosek::kSolStaDualInfeasCer) return Status::DualInfeasible;
  if (trm == mosek::kTrmMaxIterations) return Status::MaxIterations;
  if (trm == mosek::kTrmStall) return Status::Inaccurate;
  return Status::NumericalFailure;
}

// A MOSEK environment with a licence checked out, or the code that refused it (then `env`
// stays null).
mosek::Res open_licensed_env(const mosek::Api& api, mosek::Env& env) {
  mosek::Res r = api.makeenv(&env, nullptr);
  if (r == mosek::kOk) r = api.checkoutlicense(env, mosek::kFeaturePts);
  if (r != mosek::kOk && env) api.deleteenv(&env);
  return r;
}

std::string licence_refused(const mosek::Api& api, mosek::Res code) {
  return "no usable licence: " + mosek::describe(api, code);
}

// Deletes the task however solve() leaves.
struct TaskGuard {
  const mosek::Api& api;
  mosek::Task task = nullptr;
  ~TaskGuard() {
    if (task) api.deletetask(&task);
  }
};

}  // namespace

void MosekSettings::validate() const {
  if (threads < 1) throw InvalidInputError("mosek.threads", "must be >= 1");
  if (max_iterations < 1) throw InvalidInputError("mosek.max_iterations", "must be >= 1");
  for (const double tol : {tol_pfeas, tol_dfeas, tol_rel_gap})
    if (!(tol > 0.0) || !std::isfinite(tol)) throw InvalidInputError("mosek.tol", "tolerances must be finite and > 0");
}

MosekAvailability mosek_availability(const std::string& library) {
  MosekAvailability out;
  out.library = library_path(library);
  std::string error;
  const mosek::Api* api = mosek::load(out.library, error);
  if (!api) {
    out.reason = error;
    return out;
  }
  mosek::Int major = 0, minor = 0, revision = 0;
  api->getversion(&major, &minor, &revision);
  out.version = std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(revision);
  mosek::Env env = nullptr;
  const mosek::Res r = open_licensed_env(*api, env);
  if (r != mosek::kOk) out.reason = licence_refused(*api, r);
  if (env) api->deleteenv(&env);
  out.available = out.reason.empty();
  return out;
}

struct MosekBackend::Impl {
  const mosek::Api* api = nullptr;
  mosek::Env env = nullptr;
  std::unique_ptr<CentralizedQpBuilder> builder;
  ~Impl() {
    if (env) api->deleteenv(&env);
  }
};

MosekBackend::MosekBackend(MosekSettings settings) : settings_(std::move(settings)), impl_(std::make_unique<Impl>()) {
  settings_.validate();
}

MosekBackend::~MosekBackend() = default;

void MosekBackend::setup(const Problem& problem) {
  const std::string library = library_path(settings_.library);
  const std::string where = " (library " + library + ")";
  std::string error;
  Impl& m = *impl_;
  m.api = mosek::load(library, error);
  if (!m.api) throw SolverUnavailableError("mosek", error + where);
  if (!m.env) {  // the licence is checked out once per backend, on the environment it keeps
    const mosek::Res r = open_licensed_env(*m.api, m.env);
    if (r != mosek::kOk) throw SolverUnavailableError("mosek", licence_refused(*m.api, r) + where);
  }
  m.builder = std::make_unique<CentralizedQpBuilder>(problem);
}

QpSolveResult MosekBackend::solve(const Linearization& linearization, const Trajectory& /*linearization_point*/) {
  if (!impl_->builder) throw InvalidInputError("mosek", "solve() called before setup()");
  const mosek::Api& api = *impl_->api;
  const detail::Stopwatch t0;
  const SparseQP& qp = impl_->builder->update(linearization);
  const int n = qp.num_variables(), m = qp.num_rows();
  QpSolveResult result;
  TaskGuard guard{api};
  // Every call is checked; the first failure becomes the result's status text.
  mosek::Res r = api.maketask(impl_->env, m, n, &guard.task);
  auto step = [&](mosek::Res code) {
    if (r == mosek::kOk) r = code;
  };
  if (r == mosek::kOk) {
    step(api.appendvars(guard.task, n));
    step(api.appendcons(guard.task, m));
    step(api.putcfix(guard.task, qp.constant));
    step(api.putcslice(guard.task, 0, n, qp.q.data()));
    const Bounds vars = bounds_of(qp.var_lower, qp.var_upper), rows = bounds_of(qp.row_lower, qp.row_upper);
    step(api.putvarboundslice(guard.task, 0, n, vars.key.data(), vars.lower.data(), vars.upper.data()));
    step(api.putconboundslice(guard.task, 0, m, rows.key.data(), rows.lower.data(), rows.upper.data()));
    const Triplets A = triplets_of(qp.A, false), P = triplets_of(qp.P, true);
    step(api.putaijlist(guard.task, static_cast<mosek::Int>(A.value.size()), A.row.data(), A.col.data(), A.value.data()));
    step(api.putqobj(guard.task, static_cast<mosek::Int>(P.value.size()), P.row.data(), P.col.data(), P.value.data()));
    step(api.putobjsense(guard.task, mosek::kMinimize));
    step(api.putintparam(guard.task, mosek::kIparLog, 0));
    step(api.putintparam(guard.task, mosek::kIparNumThreads, settings_.threads));
    step(api.putintparam(guard.task, mosek::kIparIntpntMaxIterations, settings_.max_iterations));
    step(api.putdouparam(guard.task, mosek::kDparIntpntQoTolPfeas, settings_.tol_pfeas));
    step(api.putdouparam(guard.task, mosek::kDparIntpntQoTolDfeas, settings_.tol_dfeas));
    step(api.putdouparam(guard.task, mosek::kDparIntpntQoTolRelGap, settings_.tol_rel_gap));
  }
  result.info.setup_time_s = t0.seconds();
  if (r != mosek::kOk) {
    result.info.status = Status::NumericalFailure;
    result.info.solver_status = "task setup: " + mosek::describe(api, r);
    return result;
  }

  const detail::Stopwatch t1;
  mosek::Res trm = mosek::kOk;
  r = api.optimizetrm(guard.task, &trm);
  result.info.solve_time_s = t1.seconds();
  int solsta = 0;
  if (r == mosek::kOk) r = api.getsolsta(guard.task, mosek::kSolutionInteriorPoint, &solsta);
  if (r != mosek::kOk) {
    result.info.status = Status::NumericalFailure;
    result.info.solver_status = "optimize: " + mosek::describe(api, r);
    return result;
  }
  result.info.status = map_solution_status(solsta, trm);
  result.info.solver_status = "solsta " + std::to_string(solsta) + ", termination " + mosek::describe(api, trm);
  mosek::Int iterations = 0;
  api.getintinf(guard.task, mosek::kIinfIntpntIter, &iterations);
  result.info.iterations = iterations;

  Vector z(n), y(m), slx(n), sux(n);
  step(api.getxx(guard.task, mosek::kSolutionInteriorPoint, z.data()));
  step(api.gety(guard.task, mosek::kSolutionInteriorPoint, y.data()));
  step(api.getslx(guard.task, mosek::kSolutionInteriorPoint, slx.data()));
  step(api.getsux(guard.task, mosek::kSolutionInteriorPoint, sux.data()));
  if (r != mosek::kOk) {
    result.info.status = Status::NumericalFailure;
    result.info.solver_status = "solution: " + mosek::describe(api, r);
    return result;
  }
  // MOSEK: c + Qx − Aᵀy − s_l^x + s_u^x = 0 with y = s_l^c − s_u^c; kkt.hpp's convention
  // (Pz + q + Aᵀy + y_bound = 0, positive on upper bounds) is the negation.
  const Vector row_duals = -y, bound_duals = sux - slx;
  detail::fill_solution(*impl_->builder, z, row_duals, bound_duals, result);
  const KktResiduals kkt = kkt_residuals(qp, z, row_duals, bound_duals);
  result.info.primal_residual = kkt.primal;
  result.info.dual_residual = kkt.dual;
  return result;
}

}  // namespace turboadmm
