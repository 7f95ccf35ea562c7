#include "turboadmm/backends/admm/admm_backend.hpp"

#include <omp.h>

#include <algorithm>
#include <sstream>

#include "common/stopwatch.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

// (pair, side): side 0 means the agent is the pair's i, side 1 its j.
struct Incidence {
  int pair;
  int side;
};

// Everything one agent's update writes. Only the thread that updates the agent touches it.
struct AgentData {
  AgentData(AgentQp&& q) : qp(std::move(q)) {}
  AgentQp qp;
  RiccatiSolution lqr;
  Vector g;                 // qpOASES gradient, z order
  Matrix h;                 // its state part, n × T (the Riccati's h_t)
  Matrix states, inputs;    // last QP solution
  Matrix positions;         // C x_t, d_p × T (t = 1..T)
  Matrix consensus_sum;     // Σ over the agent's pair copies of (y − w), d_p × T
  std::vector<Incidence> incidences;
  AgentQpOutcome outcome;
  bool by_riccati = false;       // the last update took the LQR solution
  bool by_working_set = false;   // … or the solution of qpOASES's last working set
  bool lqr_fresh = false;        // lqr was computed from this iteration's gradient
};

// Whether the LQR solution satisfies the agent's boxes (then it is the QP's optimum).
bool within_boxes(const AgentModel& a, const RiccatiSolution& s) {
  constexpr double tol = 1e-9;
  const auto T = s.inputs.cols();
  for (Eigen::Index t = 0; t < T; ++t) {
    if (((s.inputs.col(t) - a.u_max).array() > tol).any() || ((a.u_min - s.inputs.col(t)).array() > tol).any())
      return false;
    if (((s.states.col(t + 1) - a.x_max).array() > tol).any() || ((a.x_min - s.states.col(t + 1)).array() > tol).any())
      return false;
  }
  return true;
}

// H_t = Q_t + ρ·deg·CᵀC for t = 1..T (Q_T at t = T).
std::vector<Matrix> state_hessians(const AgentModel& a, int T, double rho, int degree) {
  const Matrix penalty = rho * degree * a.C.transpose() * a.C;
  std::vector<Matrix> H(T, a.Q + penalty);
  H.back() = a.Q_T + penalty;
  return H;
}

}  // namespace

struct AdmmBackend::Workspace {
  const Problem* problem = nullptr;
  AdmmSettings settings;
  std::vector<RiccatiRecursion> riccati;  // immutable after setup
  std::vector<Matrix> tracking;           // −Q_t r_t, n × T: the constant part of h
  std::vector<AgentData> agents;
  std::vector<PairConsensus> pairs;
  int threads = 1;  // settings.threads capped by cores and work items (effective_threads)
  Trajectory last_solution;

  Workspace(const Problem& p, const AdmmSettings& s) : problem(&p), settings(s) {
    const int T = p.horizon, N = p.num_agents();
    std::vector<int> degree(N, 0);
    for (const AgentPair& e : p.pairs) ++degree[e.i], ++degree[e.j];
    for (int i = 0; i < N; ++i) {
      const AgentModel& a = p.agents[i];
      const std::vector<Matrix> H = state_hessians(a, T, s.rho, degree[i]);
      riccati.emplace_back(a.A, a.B, a.R, H);
      Matrix track(a.state_dim(), T);
      for (int t = 1; t <= T; ++t) track.col(t - 1) = -(t == T ? a.Q_T : a.Q) * a.reference.col(t);
      tracking.push_back(std::move(track));
      agents.emplace_back(AgentQp(a, T, H, s.qp));  // qpOASES objects: built in one thread
      AgentData& d = agents.back();
      d.g.setZero(d.qp.num_variables());
      d.h.setZero(a.state_dim(), T);
      d.positions.setZero(p.position_dim(), T);
      d.consensus_sum.setZero(p.position_dim(), T);
    }
    pairs.resize(p.pairs.size());
    for (size_t e = 0; e < p.pairs.size(); ++e) {
      pairs[e].resize(p.position_dim(), T);
      agents[p.pairs[e].i].incidences.push_back({static_cast<int>(e), 0});
      agents[p.pairs[e].j].incidences.push_back({static_cast<int>(e), 1});
    }
  }

  double pair_distance() const { return problem->d_safe + settings.margin(problem->position_dim()); }

  // g for agent i: h_t = −Q_t r_t + ρ Cᵀ Σ_e (y_e,t − w_e,t) on x_t, zero on the inputs.
  void build_gradient(int i) {
    AgentData& d = agents[i];
    const AgentModel& a = problem->agents[i];
    const int T = problem->horizon, n = a.state_dim(), m = a.input_dim();
    // S = Σ_e (y_e − w_e) over the agent's pair copies, all steps at once (d_p × T, contiguous).
    d.consensus_sum.setZero();
    const Eigen::Index size = d.consensus_sum.size();
    double* sum = d.consensus_sum.data();
    for (const Incidence& inc : d.incidences) {
      const PairConsensus& c = pairs[inc.pair];
      const double* y = inc.side == 0 ? c.ya.data() : c.yb.data();
      const double* w = inc.side == 0 ? c.a.data() : c.b.data();
      for (Eigen::Index k = 0; k < size; ++k) sum[k] += y[k] - w[k];
    }
    d.h = tracking[i];
    d.h.noalias() += (settings.rho * a.C.transpose()).lazyProduct(d.consensus_sum);
    for (int t = 0; t < T; ++t) d.g.segment(t * (n + m) + m, n) = d.h.col(t);  // x_t+1 lives after u_t
  }

  // Turbo's exact shortcuts, cheapest first; each returns whether it solved the agent QP.
  bool try_working_set(AgentData& d) {
    if (!settings.working_set_reuse || !d.qp.has_working_set()) return false;
    d.outcome = d.qp.solve_by_working_set(d.g);
    d.by_working_set = d.outcome.status == Status::Solved;
    if (d.by_working_set) d.qp.unpack(d.states, d.inputs);
    return d.by_working_set;
  }

  bool try_riccati(int i) {
    AgentData& d = agents[i];
    const AgentModel& a = problem->agents[i];
    riccati[i].solve(a.x0, d.h, d.lqr);
    d.lqr_fresh = true;
    if (!within_boxes(a, d.lqr)) return false;
    d.by_riccati = true;
    d.outcome = AgentQpOutcome{Status::Solved, 0, false, 0};
    d.states = d.lqr.states;
    d.inputs = d.lqr.inputs;
    return true;
  }

  void solve_with_qpoases(int i, bool first_of_fresh_solve) {
    AgentData& d = agents[i];
    const AdmmVariant v = settings.variant;
    if (v == AdmmVariant::Base || (first_of_fresh_solve && v == AdmmVariant::Hotstart)) {
      d.outcome = d.qp.solve_cold(d.g);
    } else if (v == AdmmVariant::Turbo && (first_of_fresh_solve || !d.qp.is_initialized())) {
      if (!d.lqr_fresh) riccati[i].solve(problem->agents[i].x0, d.h, d.lqr);
      d.outcome = d.qp.solve_warm(d.g, d.lqr);
    } else {
      d.outcome = d.qp.solve_hot(d.g);
    }
    if (d.outcome.status == Status::Solved) d.qp.unpack(d.states, d.inputs);
  }

  void update_agent(int i, bool first_of_fresh_solve) {
    build_gradient(i);
    AgentData& d = agents[i];
    d.by_riccati = d.by_working_set = d.lqr_fresh = false;
    const bool turbo = settings.variant == AdmmVariant::Turbo;
    const bool solved = turbo && ((!first_of_fresh_solve && try_working_set(d)) ||
                                  (settings.riccati_shortcut && try_riccati(i)));
    if (!solved) solve_with_qpoases(i, first_of_fresh_solve);
    if (d.outcome.status == Status::Solved)
      d.positions.noalias() = problem->agents[i].C.lazyProduct(d.states.rightCols(problem->horizon));
  }

  void update_pair(int e, const Linearization& lin) {
    const AgentPair& p = problem->pairs[e];
    pairs[e].update(lin.normals[e], agents[p.i].positions, agents[p.j].positions, pair_distance(),
                    settings.over_relaxation, settings.projection, settings.eps_rel > 0.0);
  }

  // A fresh start: consensus at the projected positions of the linearization point, duals 0.
  void reset_consensus(const Linearization& lin, const Trajectory& point) {
    const int T = problem->horizon;
    for (size_t e = 0; e < pairs.size(); ++e) {
      const AgentPair& p = problem->pairs[e];
      const Matrix pi = problem->agents[p.i].C * point.states[p.i].rightCols(T);
      const Matrix pj = problem->agents[p.j].C * point.states[p.j].rightCols(T);
      pairs[e].reset(lin.normals[e], pi, pj, pair_distance(), settings.projection);
    }
  }

  bool is_last_solution(const Trajectory& point) const {
    if (last_solution.empty() || point.states.size() != last_solution.states.size()) return false;
    for (size_t i = 0; i < point.states.size(); ++i)
      if (point.states[i] != last_solution.states[i] || point.inputs[i] != last_solution.inputs[i]) return false;
    return true;
  }
};

namespace {

// More threads than cores makes every one of the loop's barriers wait out a scheduler slice
// (seconds per QP), and more than max(agents, pairs) leaves threads with nothing to do.
int effective_threads(int requested, const Problem& p) {
  const int work_items = std::max(p.num_agents(), static_cast<int>(p.pairs.size()));
  return std::max(1, std::min({requested, omp_get_num_procs(), work_items}));
}

}  // namespace

AdmmBackend::AdmmBackend(AdmmSettings settings) : settings_(std::move(settings)) { settings_.validate(); }
AdmmBackend::~AdmmBackend() = default;

std::string AdmmBackend::name() const { return to_string(settings_.variant); }

int AdmmBackend::threads() const { return work_ ? work_->threads : 0; }

void AdmmBackend::setup(const Problem& problem) {
  work_ = std::make_unique<Workspace>(problem, settings_);
  work_->threads = effective_threads(settings_.threads, problem);
  info_ = AdmmInfo{};
  info_.threads = work_->threads;
}

namespace {

// The serial part of one iteration: reduce the pairs' residual pieces, test convergence.
struct Convergence {
  double primal = 0.0, dual = 0.0, primal_tol = 0.0, dual_tol = 0.0;
};

Convergence reduce_residuals(const std::vector<PairConsensus>& pairs, const AdmmSettings& s) {
  double primal = 0.0, change = 0.0, position = 0.0, dual = 0.0;
  for (const PairConsensus& c : pairs) {  // max is exact: the result is independent of thread count
    primal = std::max(primal, c.primal);
    change = std::max(change, c.change);
    position = std::max(position, c.position);
    dual = std::max(dual, c.dual);
  }
  Convergence r;
  r.primal = primal;
  r.dual = s.rho * change;
  r.primal_tol = s.eps_abs + s.eps_rel * position;
  r.dual_tol = s.eps_abs + s.eps_rel * s.rho * dual;
  return r;
}

std::string failure_message(int agent, int iteration, const AgentQpOutcome& o) {
  std::ostringstream s;
  s << "qpOASES failed on agent " << agent << " at ADMM iteration " << iteration << ": " << to_string(o.status)
    << " (" << qpoases_message(o.qpoases_code) << ")";
  return s.str();
}

}  // namespace

QpSolveResult AdmmBackend::solve(const Linearization& lin, const Trajectory& point) {
  const detail::Stopwatch t_total;
  QpSolveResult result;
  info_ = AdmmInfo{};
  if (!work_) {
    info_.status = result.info.status = Status::InvalidInput;
    info_.message = result.info.solver_status = "solve() called before setup()";
    return result;
  }
  Workspace& w = *work_;
  const Problem& p = *w.problem;
  const AdmmSettings& s = settings_;
  const int N = p.num_agents(), E = static_cast<int>(p.pairs.size());
  info_.carried_over = s.carry_over && w.is_last_solution(point);
  if (!info_.carried_over) w.reset_consensus(lin, point);
  const bool fresh = !info_.carried_over;
  info_.threads = w.threads;

  bool stop = false;
  int failed_agent = -1;
  double t_agents_done = 0.0, t_pairs_done = 0.0, t_iteration_start = 0.0;
  Convergence conv;
#pragma omp parallel num_threads(w.threads) if (w.threads > 1)
  for (int k = 1; !stop; ++k) {
#pragma omp for schedule(static)
    for (int i = 0; i < N; ++i) w.update_agent(i, fresh && k == 1);
#pragma omp master
    t_agents_done = t_total.seconds();
#pragma omp for schedule(static)
    for (int e = 0; e < E; ++e) w.update_pair(e, lin);
#pragma omp single
    {
      t_pairs_done = t_total.seconds();
      info_.iterations = k;
      long qp_iterations = 0;
      for (int i = 0; i < N; ++i) {
        const AgentQpOutcome& o = w.agents[i].outcome;
        qp_iterations += o.iterations;
        info_.hotstart_fallbacks += o.fell_back ? 1 : 0;
        info_.riccati_solutions += w.agents[i].by_riccati ? 1 : 0;
        info_.working_set_solutions += w.agents[i].by_working_set ? 1 : 0;
        if (o.status != Status::Solved && failed_agent < 0) failed_agent = i;
      }
      info_.qp_iterations += qp_iterations;
      conv = reduce_residuals(w.pairs, s);
      if (s.record_history) info_.history.push_back({conv.primal, conv.dual, qp_iterations});
      if (failed_agent >= 0) {
        info_.status = w.agents[failed_agent].outcome.status;
        info_.message = failure_message(failed_agent, k, w.agents[failed_agent].outcome);
        stop = true;
      } else if (conv.primal <= conv.primal_tol && conv.dual <= conv.dual_tol) {
        info_.status = Status::Solved;
        stop = true;
      } else if (k >= s.max_iterations) {
        info_.status = Status::MaxIterations;
        info_.message = "ADMM iteration limit (" + std::to_string(s.max_iterations) + ") reached";
        stop = true;
      } else if (t_total.seconds() > s.time_limit_s) {
        info_.status = Status::TimeLimit;
        info_.message = "ADMM time limit reached";
        stop = true;
      }
      const double now = t_total.seconds();
      info_.agent_time_s += t_agents_done - t_iteration_start;
      info_.pair_time_s += t_pairs_done - t_agents_done;
      info_.residual_time_s += now - t_pairs_done;
      t_iteration_start = now;
    }  // implicit barrier: every thread sees `stop`
  }

  info_.primal_residual = conv.primal;
  info_.dual_residual = conv.dual;
  info_.primal_tolerance = conv.primal_tol;
  info_.dual_tolerance = conv.dual_tol;
  if (info_.status == Status::Solved) info_.message = "converged";

  result.info.status = info_.status;
  result.info.solver_status = info_.message;
  result.info.iterations = info_.iterations;
  result.info.inner_iterations = info_.qp_iterations;
  result.info.hotstart_fallbacks = info_.hotstart_fallbacks;
  result.info.primal_residual = info_.primal_residual;
  result.info.dual_residual = info_.dual_residual;
  if (failed_agent < 0) {
    for (int i = 0; i < N; ++i) {
      result.trajectory.states.push_back(w.agents[i].states);
      result.trajectory.inputs.push_back(w.agents[i].inputs);
    }
    result.info.objective = objective(p, result.trajectory);
    w.last_solution = result.trajectory;
  } else {
    w.last_solution = Trajectory{};
  }
  info_.total_time_s = t_total.seconds();
  result.info.solve_time_s = info_.total_time_s;
  return result;
}

}  // namespace turboadmm
