#include "backends/admm/admm_engine.hpp"

#include "backends/admm/condensing.hpp"
#include "common/iteration_team.hpp"
#include "common/position_columns.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/problem/reachability.hpp"
#include "turboadmm/problem/obstacle.hpp"

#include <omp.h>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <sstream>
#include <string>

namespace turboadmm::detail {

namespace {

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

// H_t = Q_t + ρ·deg_t·CᵀC for t = 1..T (Q_T at t = T), deg_t the agent's copies at step t.
std::vector<Matrix> state_hessians(const AgentModel& a, double rho, const Eigen::VectorXi& degree) {
  const Eigen::Index T = degree.size();
  const Matrix CtC = a.C.transpose() * a.C;
  std::vector<Matrix> H;
  H.reserve(T);
  for (Eigen::Index t = 0; t < T; ++t) H.push_back((t + 1 == T ? a.Q_T : a.Q) + rho * degree(t) * CtC);
  return H;
}

// A copy out of the consensus: its two copies and duals at that step are zero (y − w adds nothing).
void clear_copy(PairConsensus& c, Eigen::Index t) {
  for (Matrix* m : {&c.a, &c.b, &c.ya, &c.yb}) m->col(t).setZero();
}

// Cores that no other task is running on right now: the machine's runnable tasks (the thread
// team's own reading, this thread included). All cores where it cannot be read.
int free_cores() {
  const int cores = omp_get_num_procs();
  const int running = runnable_tasks();
  return running < 0 ? cores : std::clamp(cores - (running - 1), 1, cores);
}

// More threads than cores makes the loop's barriers wait for descheduled threads, and more
// than max(agents, pairs) leaves threads with nothing to do.
int effective_threads(int requested, const Problem& p) {
  const int work_items = std::max(p.num_agents(), static_cast<int>(p.pairs.size()));
  if (requested == 0) requested = free_cores();
  return std::max(1, std::min({requested, omp_get_num_procs(), work_items}));
}

}  // namespace

AdmmEngine::AdmmEngine(const Problem& p, const AdmmSettings& s)
    : problem_(&p), settings_(s), threads_(effective_threads(s.threads, p)) {
  const int T = p.horizon, N = p.num_agents();
  active_.assign(p.pairs.size(), std::vector<unsigned char>(T, 1));
  reachable_ = active_;
  pair_index_ = std::make_unique<PairIndex>(p);
  for (const AgentPair& pair : p.pairs) {
    pair_required_.push_back(p.pair_distance(pair));
    pair_distance_.push_back(pair_required_.back() + margin());
  }
  max_pair_required_ = p.max_pair_distance();
  // Every copy active: each agent's degree is its number of pairs, at every step.
  built_degree_.assign(static_cast<size_t>(N), Eigen::VectorXi::Zero(T));
  for (const AgentPair& pair : p.pairs) built_degree_[pair.i].array() += 1, built_degree_[pair.j].array() += 1;
  // Agents with the same A, B, R and state Hessians (a fleet of identical agents: every copy
  // active, so the same degrees) share one condensed Hessian and inverse: the first of each
  // kind is built, the others copy it (AgentQp's twin).
  struct Kind {
    int agent;
    std::vector<Matrix> H;
  };
  std::vector<Kind> kinds;
  agents_.reserve(static_cast<size_t>(N));
  obstacle_rows_ = plan_obstacle_rows(p);
  const std::vector<int> no_rows;
  for (int i = 0; i < N; ++i) {
    const AgentModel& a = p.agents[i];
    std::vector<Matrix> H = state_hessians(a, s.rho, built_degree_[i]);
    const AgentQp* twin = nullptr;
    for (const Kind& k : kinds) {
      const AgentModel& b = p.agents[k.agent];
      if (a.A.rows() == b.A.rows() && a.B.cols() == b.B.cols() && a.A == b.A && a.B == b.B && a.R == b.R && H == k.H) {
        twin = &agents_[k.agent].qp;
        break;
      }
    }
    if (twin == nullptr) kinds.push_back({i, H});
    riccati_.emplace_back();  // built at first use: with the maps answering, many agents never need it
    tracking_term(a, T, tracking_.emplace_back());  // h0: the agent QP's constant state gradient
    const std::vector<int>& rows = obstacle_rows_.empty() ? no_rows : obstacle_rows_[i].step;
    agents_.emplace_back(AgentQp(a, T, H, s.qp, twin, rows));  // qpOASES objects: built in one thread
    AgentData& d = agents_.back();
    d.hessian_degree = built_degree_[i];
    d.riccati_stale = true;
    d.qp.set_gradient_model(tracking_[i], s.rho * a.C.transpose());  // h = −Q r + ρ Cᵀ Σ(y − w)
    d.g.setZero(d.qp.num_variables());
    // Until the first solved update: the zero-input rollout (an agent whose first QP fails
    // still has a trajectory of the right shape to measure and report).
    d.inputs.setZero(a.input_dim(), T);
    d.states.resize(a.state_dim(), T + 1);
    d.states.col(0) = a.x0;
    for (int t = 0; t < T; ++t) d.states.col(t + 1).noalias() = a.A * d.states.col(t);
    d.h.setZero(a.state_dim(), T);
    d.positions.setZero(p.position_dim(), T);
    d.consensus_sum.setZero(p.position_dim(), T);
  }
  pairs_.resize(p.pairs.size());
  for (PairConsensus& c : pairs_) c.resize(p.position_dim(), T);
  squared_distance_scratch_.assign(static_cast<size_t>(kLoopShares) * T, 0.0);
  index_active_runs();  // every copy active: the agents' incidence lists at their longest
}

double AdmmEngine::margin() const { return settings_.margin(problem_->position_dim()); }

double AdmmEngine::max_move(const Linearization& lin) const {
  return lin.is_elastic() ? lin.elastic_weight / settings_.rho : kHardPairSet;
}

namespace {

// P = C X_{1..T}, the sizes fixed at compile time where they are the usual ones (DP, N > 0):
// runtime-sized loops (or Eigen's lazy product) of these small sizes cost some ten
// instructions per multiply-add, and this runs after every agent update.
template <int DP, int N>
void multiply_positions(Eigen::Index dp_runtime, Eigen::Index n_runtime, const double* c, const double* x, double* p,
                        Eigen::Index T) {
  const Eigen::Index dp = DP > 0 ? DP : dp_runtime, n = N > 0 ? N : n_runtime;
  for (Eigen::Index t = 0; t < T; ++t, x += n, p += dp)
    for (Eigen::Index k = 0; k < dp; ++k) {
      double v = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) v += c[k + j * dp] * x[j];
      p[k] = v;
    }
}

void positions_from_states(const Matrix& C, const Matrix& states, Matrix& positions) {
  const Eigen::Index dp = C.rows(), n = C.cols(), T = positions.cols();
  const double* x1 = states.data() + n;
  if (dp == 2 && n == 4)  // 2-D double integrator
    multiply_positions<2, 4>(dp, n, C.data(), x1, positions.data(), T);
  else if (dp == 3 && n == 6)  // 3-D
    multiply_positions<3, 6>(dp, n, C.data(), x1, positions.data(), T);
  else
    multiply_positions<0, 0>(dp, n, C.data(), x1, positions.data(), T);
}

}  // namespace

// S = Σ_e (y_e − w_e) over the agent's pair copies, all steps at once (d_p × T, contiguous).
void AdmmEngine::sum_consensus(int i) {
  AgentData& d = agents_[i];
  d.consensus_sum.setZero();
  const Eigen::Index dp = d.consensus_sum.rows();
  double* sum = d.consensus_sum.data();
  for (const Incidence& inc : d.active_incidences) {  // a pair without active copies adds 0
    const PairConsensus& c = pairs_[inc.pair];
    const double* y = inc.side == 0 ? c.ya.data() : c.yb.data();
    const double* w = inc.side == 0 ? c.a.data() : c.b.data();
    // Only the pair's active steps: the others are 0 (y = w = 0 out of the consensus), and most
    // of a pair's steps are out.
    for (const StepRun& run : active_runs_[inc.pair])  // plain loops: runs are a few entries long
      for (Eigen::Index k = dp * run.first; k < dp * (run.first + run.count); ++k) sum[k] += y[k] - w[k];
  }
}

// g for agent i from its consensus sum: h_t = −Q_t r_t + ρ Cᵀ S_t on x_t, zero on the inputs.
void AdmmEngine::build_gradient(int i) {
  AgentData& d = agents_[i];
  const AgentModel& a = problem_->agents[i];
  const int T = problem_->horizon, n = a.state_dim(), m = a.input_dim();
  d.h = tracking_[i];
  d.h.noalias() += (settings_.rho * a.C.transpose()).lazyProduct(d.consensus_sum);
  for (int t = 0; t < T; ++t) d.g.segment(t * (n + m) + m, n) = d.h.col(t);  // x_t+1 lives after u_t
}

// Turbo's exact shortcuts, cheapest first; each returns whether it solved the agent QP.
bool AdmmEngine::try_working_set(AgentData& d) {
  if (!settings_.working_set_reuse || !d.qp.has_working_set()) return false;
  d.outcome = d.qp.solve_by_working_set(d.consensus_sum.reshaped(), d.states, d.inputs);
  d.maps_built = d.outcome.maps_built;
  d.by_working_set = d.outcome.status == Status::Solved;
  return d.by_working_set;
}

bool AdmmEngine::try_riccati(int i) {
  AgentData& d = agents_[i];
  const AgentModel& a = problem_->agents[i];
  const RiccatiRecursion* lqr = riccati(i);
  if (lqr == nullptr) return false;
  lqr->solve(a.x0, d.h, d.lqr);
  d.lqr_fresh = true;
  if (!within_boxes(a, d.lqr) || !obstacle_rows_hold(i, d.lqr.states)) return false;
  d.by_riccati = true;
  d.outcome = AgentQpOutcome{Status::Solved, 0, false, 0};
  d.states = d.lqr.states;
  d.inputs = d.lqr.inputs;
  return true;
}

void AdmmEngine::solve_with_qpoases(int i, bool first_of_fresh_solve) {
  AgentData& d = agents_[i];
  const AdmmVariant v = settings_.variant;
  if (v != AdmmVariant::Base && !first_of_fresh_solve && d.qp.has_kept_working_set()) {
    d.outcome = d.qp.solve_from_kept_working_set(d.g);  // the Hessian changed (active copies)
  } else if (v == AdmmVariant::Base || (first_of_fresh_solve && v == AdmmVariant::Hotstart)) {
    d.outcome = d.qp.solve_cold(d.g);
  } else if (v == AdmmVariant::Turbo && (first_of_fresh_solve || !d.qp.is_initialized())) {
    const RiccatiRecursion* lqr = d.lqr_fresh ? nullptr : riccati(i);
    if (lqr != nullptr) lqr->solve(problem_->agents[i].x0, d.h, d.lqr);
    d.outcome = d.lqr_fresh || lqr != nullptr ? d.qp.solve_warm(d.g, d.lqr) : d.qp.solve_cold(d.g);
  } else {
    d.outcome = d.qp.solve_hot(d.g);
  }
  if (d.outcome.status == Status::Solved) d.qp.unpack(d.states, d.inputs);
}

void AdmmEngine::update_agent(int i, bool first_of_fresh_solve) {
  AgentData& d = agents_[i];
  if (d.hessian_pending) {
    build_agent_hessians(i, d.hessian_degree);
    d.hessian_pending = false;
  }
  if (d.obstacle_rows_pending) {
    d.qp.set_obstacle_rows(obstacle_rows_[i].normals, obstacle_rows_[i].offsets);
    d.obstacle_rows_pending = false;
  }
  sum_consensus(i);
  d.by_riccati = d.by_working_set = d.lqr_fresh = false;
  d.maps_built = 0;
  const bool turbo = settings_.variant == AdmmVariant::Turbo;
  // The maps read the consensus sum itself; the gradient is built only for the paths after them.
  bool solved = turbo && try_working_set(d);
  if (!solved) {
    build_gradient(i);
    solved = turbo && settings_.riccati_shortcut && try_riccati(i);
  }
  if (!solved) solve_with_qpoases(i, first_of_fresh_solve);
  d.ever_solved = d.ever_solved || d.outcome.status == Status::Solved;
  if (d.outcome.status == Status::Solved) positions_from_states(problem_->agents[i].C, d.states, d.positions);
}

void AdmmEngine::update_pair(int e, const Linearization& lin, const PairConsensus::StepRecord* record) {
  const AgentPair& p = problem_->pairs[e];
  pairs_[e].update(lin.normals[e], agents_[p.i].positions, agents_[p.j].positions, pair_distance(e),
                   settings_.over_relaxation, settings_.projection, settings_.eps_rel > 0.0, max_move(lin),
                   &active_runs_[e], record, interval_rows(lin, e));
}

IntervalRows AdmmEngine::interval_rows(const Linearization& lin, int e) const {
  if (!lin.has_intervals()) return {};
  return {&lin.interval_normals[e], pair_distance(e) + lin.interval_margin};
}

void AdmmEngine::set_between_samples(bool on) {
  if (on && settings_.projection == PairProjection::Exact)
    throw InvalidInputError("admm.projection", "sub-sample constraints need the half-space pair sets");
  between_samples_ = on;
  follow_start_gaps();
}

void AdmmEngine::follow_start_gaps() {
  if (!between_samples_) return;
  start_gaps_.resize(problem_->position_dim(), num_pairs());
  for (int e = 0; e < num_pairs(); ++e) {
    const AgentPair& p = problem_->pairs[e];
    start_gaps_.col(e) = problem_->agents[p.i].C * problem_->agents[p.i].x0 - problem_->agents[p.j].C * problem_->agents[p.j].x0;
  }
}

namespace {

// The point c of the chord from r0 to r1 closest to the origin (d_p ≤ 3 entries each, as
// linearization.hpp's closest_chord_point, on raw arrays: the loop's serial parts call it per
// copy); returns ‖c‖².
double closest_chord_point(const double* r0, const double* r1, int dp, double* c) {
  double along = 0.0, length2 = 0.0;
  for (int k = 0; k < dp; ++k) along -= r0[k] * (r1[k] - r0[k]), length2 += (r1[k] - r0[k]) * (r1[k] - r0[k]);
  const double s = length2 > 0.0 ? std::clamp(along / length2, 0.0, 1.0) : 0.0;
  double d2 = 0.0;
  for (int k = 0; k < dp; ++k) {
    c[k] = r0[k] + s * (r1[k] - r0[k]);
    d2 += c[k] * c[k];
  }
  return d2;
}

double chord_distance_squared(const double* r0, const double* r1, int dp) {
  double c[3];
  return closest_chord_point(r0, r1, dp, c);
}

}  // namespace

void AdmmEngine::relative_at(int e, int step, double* out) const {
  const AgentPair& p = problem_->pairs[e];
  const int dp = problem_->position_dim();
  if (step == 0) {
    for (int k = 0; k < dp; ++k) out[k] = start_gaps_(k, e);
    return;
  }
  const int t = step - 1;
  const bool copy = active_[e][t] != 0;
  const double* a = copy ? pairs_[e].a.data() : agents_[p.i].positions.data();
  const double* b = copy ? pairs_[e].b.data() : agents_[p.j].positions.data();
  for (int k = 0; k < dp; ++k) out[k] = a[dp * t + k] - b[dp * t + k];
}

void AdmmEngine::lower_to_chords(int e, const Matrix& pi, const Matrix& pj, double* distance2) const {
  const int dp = problem_->position_dim(), T = problem_->horizon;
  double prev[3], cur[3];
  relative_at(e, 0, prev);
  for (int t = 0; t < T; ++t) {  // interval (t, t + 1): before copy t, after copy t − 1
    for (int k = 0; k < dp; ++k) cur[k] = pi(k, t) - pj(k, t);
    const double chord2 = chord_distance_squared(prev, cur, dp);
    distance2[t] = std::min(distance2[t], chord2);
    if (t > 0) distance2[t - 1] = std::min(distance2[t - 1], chord2);
    std::copy(cur, cur + dp, prev);
  }
}

void AdmmEngine::build_agent_hessians(int i, const Eigen::VectorXi& degree) {
  const AgentModel& a = problem_->agents[i];
  agents_[i].qp.change_state_hessians(a, state_hessians(a, settings_.rho, degree));
  agents_[i].riccati_stale = true;  // rebuilt when next used: with the maps answering, rarely
}

const RiccatiRecursion* AdmmEngine::riccati(int i) {
  AgentData& d = agents_[i];
  if (d.riccati_stale) {
    d.riccati_stale = false;
    riccati_[i].reset();
    const AgentModel& a = problem_->agents[i];
    // This runs in the agents' parallel phase, where an exception would end the program: a
    // recursion that cannot be built (R + BᵀPB not numerically positive definite, at an
    // extreme ρ) only takes away the shortcut and the warm start (qpOASES starts cold).
    try {
      riccati_[i].emplace(a.A, a.B, a.R, state_hessians(a, settings_.rho, d.hessian_degree));
    } catch (const InvalidInputError&) {
    }
  }
  return riccati_[i] ? &*riccati_[i] : nullptr;
}

namespace {
constexpr unsigned char kInactive = 0, kActive = 1;
constexpr double kNegligibleMultiplier = 1e-8;  // objective units per metre
}  // namespace

bool AdmmEngine::uses_near_pairs() const { return !between_samples_ && num_agents() >= kNearPairAgents; }

double AdmmEngine::largest_pair_distance(double factor) const {
  return (1.0 + factor) * max_pair_required_ + margin();
}

double AdmmEngine::copy_reach(int e, double factor) const { return pair_distance(e) + factor * pair_required_[e]; }

// Only a copy whose pair step did not act (y = 0 up to rounding) may leave: far agents can have
// copies in contact, early on or at a large elastic weight, and dropping such a copy's force
// makes the agents jump.
bool AdmmEngine::copy_may_leave(int e, int t, double distance2, double leave) const {
  const int dp = problem_->position_dim();
  const PairConsensus& c = pairs_[e];
  const double d = copy_reach(e, leave);
  return distance2 > d * d &&
         settings_.rho * std::max(column_max_abs(c.ya.data(), dp, t), column_max_abs(c.yb.data(), dp, t)) <=
             kNegligibleMultiplier;
}

void AdmmEngine::leave_copy(int e, int t) {
  clear_copy(pairs_[e], t);
  active_[e][t] = kInactive;
}

void AdmmEngine::join_copy(int e, int t) {  // w = C x at the agents' last positions, y = 0
  PairConsensus& c = pairs_[e];
  c.a.col(t) = agents_[problem_->pairs[e].i].positions.col(t);
  c.b.col(t) = agents_[problem_->pairs[e].j].positions.col(t);
  c.ya.col(t).setZero();
  c.yb.col(t).setZero();
  active_[e][t] = kActive;
}

std::vector<const double*>& AdmmEngine::agent_position_columns(const std::vector<Matrix>& positions) const {
  position_columns_.resize(positions.size());
  for (size_t i = 0; i < positions.size(); ++i) position_columns_[i] = positions[i].data();
  return position_columns_;
}

std::vector<const double*>& AdmmEngine::last_position_columns() const {
  position_columns_.resize(agents_.size());
  for (size_t i = 0; i < agents_.size(); ++i) position_columns_[i] = agents_[i].positions.data();
  return position_columns_;
}

int AdmmEngine::update_active_copies(double join, double leave, LoopRunner& runner) {
  if (!uses_near_pairs()) return update_every_copy(join, leave, runner);
  const int T = problem_->horizon, dp = problem_->position_dim();
  // Leaving: the active copies only. Joining: the inactive copies of the pairs the grid finds
  // within the largest join distance (a copy farther apart cannot join).
  std::vector<std::pair<int, int>>& leaving = leaving_scratch_;
  std::vector<std::pair<int, int>>& joining = joining_scratch_;
  leaving.clear(), joining.clear();
  for_each_active_copy([&](int e, int t) {
    const double d2 = column_distance_squared(agents_[problem_->pairs[e].i].positions.data(),
                                              agents_[problem_->pairs[e].j].positions.data(), dp, t);
    if (copy_may_leave(e, t, d2, leave)) leaving.emplace_back(e, t);
  });
  near_search_.for_each(*pair_index_, last_position_columns(), dp, T, largest_pair_distance(join),
                        [&](int e, int t, double d2) {
                          const double d = copy_reach(e, join);
                          if (!active_[e][t] && reachable_[e][t] && d2 < d * d) joining.emplace_back(e, t);
                        });
  for (const auto& [e, t] : leaving) leave_copy(e, t);
  for (const auto& [e, t] : joining) join_copy(e, t);
  const int changed = static_cast<int>(leaving.size() + joining.size());
  if (changed > 0) follow_active_copies();
  return changed;
}

int AdmmEngine::update_every_copy(double join, double leave, LoopRunner& runner) {
  const int T = problem_->horizon;
  const int dp = problem_->position_dim();
  // Every pair and step: O(N² T), in shares (each writes only its pairs; counts per share).
  int changed_in[kLoopShares] = {};
  runner.run(num_pairs(), [&](int share, int first, int last) {
    int changed = 0;
    double* distance2 = squared_distance_scratch_.data() + static_cast<size_t>(share) * T;
    for (int e = first; e < last; ++e) {
      const Matrix& pi = agents_[problem_->pairs[e].i].positions;
      const Matrix& pj = agents_[problem_->pairs[e].j].positions;
      const double join_reach = copy_reach(e, join);
      squared_distances(pi.data(), pj.data(), dp, T, distance2);
      if (between_samples_) lower_to_chords(e, pi, pj, distance2);
      for (int t = 0; t < T; ++t) {
        if (!reachable_[e][t]) continue;  // out for good
        if (active_[e][t] && copy_may_leave(e, t, distance2[t], leave)) {
          leave_copy(e, t);
          ++changed;
        } else if (!active_[e][t] && distance2[t] < join_reach * join_reach) {
          join_copy(e, t);
          ++changed;
        }
      }
    }
    changed_in[share] = changed;
  });
  int changed = 0;
  for (const int c : changed_in) changed += c;
  if (changed > 0) follow_active_copies();
  return changed;
}

void AdmmEngine::activate_all_copies() {
  active_ = reachable_;
  follow_active_copies();
}

void AdmmEngine::activate_copies_near(const Trajectory& point, double within) {
  if (!std::isfinite(within)) return activate_all_copies();
  const int T = problem_->horizon, dp = problem_->position_dim();
  reset_positions_.resize(static_cast<size_t>(num_agents()));
  for (int i = 0; i < num_agents(); ++i)
    reset_positions_[i].noalias() = problem_->agents[i].C * point.states[i].rightCols(T);
  if (uses_near_pairs()) {
    for (std::vector<unsigned char>& a : active_) std::fill(a.begin(), a.end(), kInactive);
    near_search_.for_each(*pair_index_, agent_position_columns(reset_positions_), dp, T, largest_pair_distance(within),
                          [&](int e, int t, double d2) {
                            const double d = copy_reach(e, within);
                            if (reachable_[e][t] && d2 < d * d) active_[e][t] = kActive;
                          });
    follow_active_copies();
    return;
  }
  std::vector<double>& distance2 = squared_distance_scratch_;  // serial: share 0's scratch
  for (int e = 0; e < num_pairs(); ++e) {
    const AgentPair& pair = problem_->pairs[e];
    const double d = copy_reach(e, within);
    squared_distances(reset_positions_[pair.i].data(), reset_positions_[pair.j].data(), dp, T, distance2.data());
    for (int t = 0; t < T; ++t) active_[e][t] = reachable_[e][t] && distance2[t] < d * d;
  }
  follow_active_copies();
}

void AdmmEngine::update_parameters() {
  const int T = problem_->horizon;
  if (!obstacle_rows_.empty()) {  // new starts: what each agent can reach, and so its rows, moved
    std::vector<ObstacleRows> plan = plan_obstacle_rows(*problem_);
    for (int i = 0; i < num_agents(); ++i) {
      if (plan[i].step == obstacle_rows_[i].step && plan[i].obstacle == obstacle_rows_[i].obstacle) continue;
      obstacle_rows_[i] = std::move(plan[i]);
      rebuild_agent_qp(i);
    }
  }
  for (int i = 0; i < num_agents(); ++i) {
    const AgentModel& a = problem_->agents[i];
    tracking_term(a, T, tracking_[i]);
    AgentData& d = agents_[i];
    d.qp.update_parameters(a.x0, tracking_[i]);
    d.lqr_fresh = false;
  }
  last_solution_ = Trajectory{};
  follow_start_gaps();
  if (exclusion_join_ >= 0.0) exclude_unreachable_copies(exclusion_join_);
}

void AdmmEngine::keep_active_copies(bool shift) {
  const int T = problem_->horizon;
  for (size_t e = 0; e < active_.size(); ++e) {
    std::vector<unsigned char>& a = active_[e];
    if (shift && T > 1) {
      const unsigned char last = a[T - 1];
      std::rotate(a.begin(), a.begin() + 1, a.end());
      a[T - 1] = last;
    }
    for (int t = 0; t < T; ++t) a[t] = a[t] && reachable_[e][t];
  }
  follow_active_copies();
}

Eigen::Index AdmmEngine::exclude_unreachable_copies(double join) {
  exclusion_join_ = join;
  const PositionBoxes boxes = reachable_positions(*problem_);
  reachable_pair_steps(*problem_, boxes, margin(), join, reachable_);
  unreachable_copies_ = 0;
  for (size_t e = 0; e < reachable_.size(); ++e)
    for (int t = 0; t < problem_->horizon; ++t) {
      if (reachable_[e][t]) continue;
      ++unreachable_copies_;
      active_[e][t] = 0;
      clear_copy(pairs_[e], t);
    }
  follow_active_copies();
  return unreachable_copies_;
}

void AdmmEngine::follow_active_copies() {
  index_active_runs();
  const std::vector<Eigen::VectorXi> degree = copy_degrees();
  for (int i = 0; i < num_agents(); ++i) {
    if (degree[i] == built_degree_[i]) continue;
    built_degree_[i] = degree[i];
    agents_[i].hessian_degree = degree[i];
    agents_[i].hessian_pending = true;
  }
}

std::vector<Eigen::VectorXi> AdmmEngine::copy_degrees() const {  // from the runs: index_active_runs first
  std::vector<Eigen::VectorXi> degree(problem_->num_agents(), Eigen::VectorXi::Zero(problem_->horizon));
  for (const int e : active_pairs_)
    for (const StepRun& run : active_runs_[e]) {
      degree[problem_->pairs[e].i].segment(run.first, run.count).array() += 1;
      degree[problem_->pairs[e].j].segment(run.first, run.count).array() += 1;
    }
  return degree;
}

bool AdmmEngine::copy_would_rejoin(double join) const {
  const int dp = problem_->position_dim(), T = problem_->horizon;
  if (uses_near_pairs()) {
    bool rejoin = false;
    near_search_.for_each(*pair_index_, last_position_columns(), dp, T, largest_pair_distance(join),
                          [&](int e, int t, double d2) {
                            const double d = copy_reach(e, join);
                            rejoin = rejoin || (!active_[e][t] && reachable_[e][t] && d2 < d * d);
                          });
    return rejoin;
  }
  std::vector<double>& distance2 = squared_distance_scratch_;  // serial: share 0's scratch
  for (int e = 0; e < num_pairs(); ++e) {
    const double join_reach = copy_reach(e, join), join2 = join_reach * join_reach;
    const Matrix& pi = agents_[problem_->pairs[e].i].positions;
    const Matrix& pj = agents_[problem_->pairs[e].j].positions;
    squared_distances(pi.data(), pj.data(), dp, T, distance2.data());
    if (between_samples_) lower_to_chords(e, pi, pj, distance2.data());
    for (int t = 0; t < T; ++t)
      if (!active_[e][t] && reachable_[e][t] && distance2[t] < join2) return true;
  }
  return false;
}

void AdmmEngine::reset_consensus(const Linearization& lin, const Trajectory& point, DualStart duals) {
  const int T = problem_->horizon;
  set_obstacle_rows(lin);
  // The agents' positions once each (not once per pair), into storage that persists.
  reset_positions_.resize(static_cast<size_t>(num_agents()));
  for (int i = 0; i < num_agents(); ++i)
    reset_positions_[i].noalias() = problem_->agents[i].C * point.states[i].rightCols(T);
  for (size_t e = 0; e < pairs_.size(); ++e) {
    const AgentPair& p = problem_->pairs[e];
    const Matrix& pi = reset_positions_[p.i];
    const Matrix& pj = reset_positions_[p.j];
    PairConsensus& c = pairs_[e];
    if (duals != DualStart::Zero) {
      dual_scratch_a_ = c.ya;
      dual_scratch_b_ = c.yb;
    }
    c.reset(lin.normals[e], pi, pj, pair_distance(static_cast<int>(e)), settings_.projection, max_move(lin), interval_rows(lin, static_cast<int>(e)));
    if (duals == DualStart::Previous) {
      c.ya = dual_scratch_a_;
      c.yb = dual_scratch_b_;
    } else if (duals == DualStart::ShiftedPrevious && T > 1) {  // column t ← t + 1, the last held
      c.ya.leftCols(T - 1) = dual_scratch_a_.rightCols(T - 1);
      c.yb.leftCols(T - 1) = dual_scratch_b_.rightCols(T - 1);
      c.ya.col(T - 1) = dual_scratch_a_.col(T - 1);
      c.yb.col(T - 1) = dual_scratch_b_.col(T - 1);
    }
    for (int t = 0; t < T; ++t)
      if (!active_[e][t]) clear_copy(c, t);
  }
}

void AdmmConvergence::record_exit(AdmmInfo& info) const {
  info.primal_residual = primal;
  info.dual_residual = dual;
  info.primal_tolerance = primal_tol;
  info.dual_tolerance = dual_tol;
  info.max_shortfall = shortfall;
}

void AgentTally::add_to(AdmmInfo& info) const {
  info.qp_iterations += qp_iterations;
  info.hotstart_fallbacks += hotstart_fallbacks;
  info.riccati_solutions += riccati_solutions;
  info.working_set_solutions += working_set_solutions;
}

AgentTally AdmmEngine::tally_agents() const {
  AgentTally t;
  for (int i = 0; i < num_agents(); ++i) {
    const AgentData& d = agents_[i];
    t.qp_iterations += d.outcome.iterations;
    t.hotstart_fallbacks += d.outcome.fell_back ? 1 : 0;
    t.riccati_solutions += d.by_riccati ? 1 : 0;
    t.working_set_solutions += d.by_working_set ? 1 : 0;
    t.maps_built += d.maps_built;
    if (d.outcome.status != Status::Solved && t.failed_agent < 0) t.failed_agent = i;
  }
  return t;
}

AdmmConvergence AdmmEngine::reduce_residuals() const {
  double primal = 0.0, change = 0.0, position = 0.0, dual = 0.0, shortfall = 0.0;
  // Over the pairs with active copies (the others' pieces would be 0, and all are ≥ 0); max is
  // exact: the result is independent of thread count.
  for (const int e : active_pairs_) {
    const PairConsensus& c = pairs_[e];
    primal = std::max(primal, c.primal);
    change = std::max(change, c.change);
    position = std::max(position, c.position);
    dual = std::max(dual, c.dual);
    shortfall = std::max(shortfall, c.shortfall);
  }
  const AdmmSettings& s = settings_;
  AdmmConvergence r;
  r.primal = primal;
  r.dual = s.rho * change;
  r.primal_tol = s.eps_abs + s.eps_rel * position;
  r.dual_tol = s.eps_abs + s.eps_rel * s.rho * dual;
  r.shortfall = shortfall;
  return r;
}

Status AdmmEngine::agent_failure_status(int agent) const {
  const AgentData& d = agents_[agent];
  if (d.outcome.status == Status::PrimalInfeasible && d.ever_solved) return Status::NumericalFailure;
  // With obstacle rows the agent's QP is a convexification: its infeasibility is not the problem's.
  if (d.outcome.status == Status::PrimalInfeasible && d.qp.num_obstacle_rows() > 0) return Status::LocallyInfeasible;
  return d.outcome.status;
}

std::string AdmmEngine::agent_failure_message(int agent, int iteration) const {
  const AgentData& d = agents_[agent];
  std::ostringstream s;
  s << "qpOASES failed on agent " << agent << " at ADMM iteration " << iteration << ": " << to_string(d.outcome.status)
    << " (" << qpoases_message(d.outcome.qpoases_code) << ")";
  const Status status = agent_failure_status(agent);
  if (status == Status::LocallyInfeasible)
    s << "; its QP holds linearized obstacle rows: that convexification is infeasible, not the problem";
  else if (status != d.outcome.status)
    s << "; the agent's QP was solved before and its feasible set never changes: a numerical failure";
  return s.str();
}

Trajectory AdmmEngine::agent_trajectory() const {
  Trajectory t;
  for (const AgentData& d : agents_) {
    t.states.push_back(d.states);
    t.inputs.push_back(d.inputs);
  }
  return t;
}

Eigen::Index AdmmEngine::state_size() const { return 4 * problem_->position_dim() * active_copies_; }

Eigen::Index AdmmEngine::state_capacity() const {
  return 4 * problem_->position_dim() * static_cast<Eigen::Index>(pairs_.size()) * problem_->horizon;
}

void AdmmEngine::index_active_runs() {
  active_runs_.resize(active_.size());  // cleared one by one: their storage stays (no allocation per period)
  for (std::vector<StepRun>& runs : active_runs_) runs.clear();
  active_copies_ = 0;
  active_pairs_.clear();
  segment_offsets_.assign(1, 0);
  for (AgentData& d : agents_) d.active_incidences.clear();
  for (size_t e = 0; e < active_.size(); ++e) {
    const std::vector<unsigned char>& on = active_[e];
    for (int t = 0; t < static_cast<int>(on.size()); ++t) {
      if (!on[t]) continue;
      if (!active_runs_[e].empty() && active_runs_[e].back().first + active_runs_[e].back().count == t)
        ++active_runs_[e].back().count;
      else
        active_runs_[e].push_back({t, 1});
      ++active_copies_;
    }
    if (active_runs_[e].empty()) continue;
    active_pairs_.push_back(static_cast<int>(e));
    segment_offsets_.push_back(4 * problem_->position_dim() * active_copies_);  // the next slot's start
    agents_[problem_->pairs[e].i].active_incidences.push_back({static_cast<int>(e), 0});
    agents_[problem_->pairs[e].j].active_incidences.push_back({static_cast<int>(e), 1});
  }
}

namespace {

// A state segment (StepRecord's layout: per run, the blocks a, b, y_a, y_b of d_p·count
// entries) → the pair's copies, for the steps of `runs`: four contiguous copies per run.
template <class Runs>
void scatter_state(const Runs& runs, int dp, const double* segment, PairConsensus& c) {
  double* to[4] = {c.a.data(), c.b.data(), c.ya.data(), c.yb.data()};
  for (const auto& r : runs) {
    const int o = dp * r.first, len = dp * r.count;
    for (double* array : to) {
      std::copy(segment, segment + len, array + o);
      segment += len;
    }
  }
}

}  // namespace

void AdmmEngine::scatter_pair(int slot, const double* segment) {
  const int e = active_pairs_[slot];
  const int dp = problem_->position_dim();
  scatter_state(active_runs_[e], dp, segment, pairs_[e]);
}

int AdmmEngine::relinearize(Linearization& lin) const {
  constexpr double coincident = 1e-9;  // m, as linearize_pairs' default tie-break distance
  const int dp = problem_->position_dim();
  int tie_breaks = 0;
  // Only the consensus' copies: a copy out of it is never read until it rejoins, and a rejoin
  // (update_active_copies, its copies at the agents' positions) is followed by this call. At
  // 50 agents some nine in ten copies are out: this loop over every pair was 5 % of a solve.
  for_each_active_copy([&](int e, int t) {
    const double *p = pairs_[e].a.data(), *q = pairs_[e].b.data();
    const double distance = column_distance(p, q, dp, t);
    if (distance > coincident) {
      double* normal = lin.normals[e].data() + dp * t;
      for (int k = 0; k < dp; ++k) normal[k] = (p[dp * t + k] - q[dp * t + k]) / distance;
    } else {
      lin.normals[e].col(t) = tie_break_normal(*problem_, problem_->pairs[e], t + 1);
      ++tie_breaks;
    }
  });
  if (lin.has_intervals()) tie_breaks += relinearize_intervals(lin);
  lin.tie_breaks = tie_breaks;
  return tie_breaks;
}

int AdmmEngine::relinearize_intervals(Linearization& lin) const {
  constexpr double coincident = 1e-9;
  const int dp = problem_->position_dim(), T = problem_->horizon;
  int tie_breaks = 0;
  for (const int e : active_pairs_) {
    double prev[3], cur[3];
    relative_at(e, 0, prev);
    for (int t = 0; t < T; ++t) {  // interval (t, t + 1)
      relative_at(e, t + 1, cur);
      double c[3];
      const double norm = std::sqrt(closest_chord_point(prev, cur, dp, c));
      double* normal = lin.interval_normals[e].data() + dp * t;
      if (norm > coincident) {
        for (int k = 0; k < dp; ++k) normal[k] = c[k] / norm;
      } else {
        lin.interval_normals[e].col(t) = tie_break_normal(*problem_, problem_->pairs[e], t + 1);
        ++tie_breaks;
      }
      std::copy(cur, cur + dp, prev);
    }
  }
  return tie_breaks;
}

void AdmmEngine::set_obstacle_rows(const Linearization& lin) {
  if (obstacle_rows_.empty()) return;
  if (lin.obstacle_rows.size() != obstacle_rows_.size())
    throw std::logic_error("AdmmEngine::set_obstacle_rows: the linearization has no obstacle rows");
  for (int i = 0; i < num_agents(); ++i) {
    const ObstacleRows& from = lin.obstacle_rows[i];
    ObstacleRows& to = obstacle_rows_[i];
    if (from.step != to.step || from.obstacle != to.obstacle)
      throw std::logic_error("AdmmEngine::set_obstacle_rows: agent " + std::to_string(i) + "'s rows are another plan");
    if (to.size() == 0 || (from.normals == to.normals && from.offsets == to.offsets)) continue;
    to.normals = from.normals;
    to.offsets = from.offsets;
    agents_[i].obstacle_rows_pending = true;
  }
}

void AdmmEngine::relinearize_obstacles(Linearization& lin) {
  if (obstacle_rows_.empty()) return;
  for (int i = 0; i < num_agents(); ++i) {
    ObstacleRows& r = lin.obstacle_rows[i];
    const Matrix& positions = agents_[i].positions;  // C x_t, t = 1..T (column t − 1)
    for (int k = 0; k < r.size(); ++k) {
      const ObstacleProximity near =
          obstacle_proximity(problem_->obstacles[r.obstacle[k]], positions.col(r.step[k] - 1));
      r.normals.col(k) = near.normal;
      r.offsets[k] = near.offset + problem_->radius(i);
    }
  }
  set_obstacle_rows(lin);
}

bool AdmmEngine::obstacle_rows_hold(int i, const Matrix& states) const {
  if (obstacle_rows_.empty()) return true;
  const ObstacleRows& r = obstacle_rows_[i];
  const Matrix& C = problem_->agents[i].C;
  for (int k = 0; k < r.size(); ++k)
    if (r.normals.col(k).dot(C * states.col(r.step[k])) < r.offsets[k] - 1e-9) return false;
  return true;
}

NormalDrift AdmmEngine::obstacle_drift() const {
  NormalDrift d;
  for (int i = 0; i < static_cast<int>(obstacle_rows_.size()); ++i) {
    const ObstacleRows& r = obstacle_rows_[i];
    const Vector& lambda = agents_[i].qp.obstacle_multipliers();
    for (int k = 0; k < r.size(); ++k) {
      const double multiplier = std::abs(lambda[k]);
      if (multiplier == 0.0) continue;
      d.largest_multiplier = std::max(d.largest_multiplier, multiplier);
      const ObstacleProximity near =
          obstacle_proximity(problem_->obstacles[r.obstacle[k]], agents_[i].positions.col(r.step[k] - 1));
      d.drift = std::max(d.drift, multiplier * (r.normals.col(k) - near.normal).norm());
    }
  }
  return d;
}

void AdmmEngine::rebuild_agent_qp(int i) {
  const AgentModel& a = problem_->agents[i];
  AgentData& d = agents_[i];
  d.qp = AgentQp(a, problem_->horizon, state_hessians(a, settings_.rho, d.hessian_degree), settings_.qp, nullptr,
                 obstacle_rows_[i].step);
  d.qp.set_gradient_model(tracking_[i], settings_.rho * a.C.transpose());
  d.hessian_pending = false;
  d.obstacle_rows_pending = obstacle_rows_[i].size() > 0;
  d.lqr_fresh = false;
}

NormalDrift AdmmEngine::stationarity_drift(const Linearization& lin) const {
  const int dp = problem_->position_dim();
  NormalDrift d;
  for_each_active_copy([&](int e, int t) {  // a copy out of the consensus has y = 0: no multiplier
    const PairConsensus& c = pairs_[e];
    const double multiplier = 0.5 * settings_.rho * (column_norm(c.ya.data(), dp, t) + column_norm(c.yb.data(), dp, t));
    if (multiplier == 0.0) return;
    d.largest_multiplier = std::max(d.largest_multiplier, multiplier);
    const double distance = column_distance(c.a.data(), c.b.data(), dp, t);
    // Coincident copies carry no normal of their own: any unit normal is as good.
    if (distance <= 1e-9) return;
    if (lin.has_intervals()) {
      d.drift = std::max(d.drift, multiplier * interval_drift(lin, e, t));
      return;
    }
    const double* normal = lin.normals[e].data() + dp * t;
    double drift2 = 0.0;
    for (int k = 0; k < dp; ++k) {
      const double g = normal[k] - (c.a(k, t) - c.b(k, t)) / distance;
      drift2 += g * g;
    }
    d.drift = std::max(d.drift, multiplier * std::sqrt(drift2));
  });
  return d;
}

double AdmmEngine::interval_drift(const Linearization& lin, int e, int t) const {
  const int dp = problem_->position_dim(), T = problem_->horizon;
  double drift = 0.0;
  for (int interval = t; interval <= std::min(t + 1, T - 1); ++interval) {  // before and after copy t
    double r0[3], r1[3], c[3];
    relative_at(e, interval, r0);
    relative_at(e, interval + 1, r1);
    const double norm = std::sqrt(closest_chord_point(r0, r1, dp, c));
    if (norm <= 1e-9) continue;  // a chord through the other agent: no normal of its own
    const double* used = lin.interval_normals[e].data() + dp * interval;
    double g2 = 0.0;
    for (int k = 0; k < dp; ++k) g2 += (used[k] - c[k] / norm) * (used[k] - c[k] / norm);
    drift = std::max(drift, std::sqrt(g2));
  }
  return drift;
}

double AdmmEngine::consensus_clearance() const {
  const int dp = problem_->position_dim();
  double clearance = std::numeric_limits<double>::infinity();
  for_each_active_copy([&](int e, int t) {
    clearance = std::min(clearance, column_distance(pairs_[e].a.data(), pairs_[e].b.data(), dp, t) -
                                        pair_required_[e]);
  });
  return clearance;
}

std::vector<Vector> AdmmEngine::pair_multipliers(const Linearization& lin) const {
  std::vector<Vector> multipliers;
  multipliers.reserve(pairs_.size());
  for (int e = 0; e < num_pairs(); ++e) {
    const PairConsensus& c = pairs_[e];
    Vector lambda(c.a.cols());
    for (Eigen::Index t = 0; t < c.a.cols(); ++t)  // with two rows per copy: their force's size
      lambda(t) = 0.5 * settings_.rho * (lin.has_intervals() ? (c.yb.col(t) - c.ya.col(t)).norm()
                                                             : lin.normals[e].col(t).dot(c.yb.col(t) - c.ya.col(t)));
    multipliers.push_back(std::move(lambda));
  }
  return multipliers;
}

bool AdmmEngine::is_last_solution(const Trajectory& point) const {
  if (last_solution_.empty() || point.states.size() != last_solution_.states.size()) return false;
  for (size_t i = 0; i < point.states.size(); ++i)
    if (point.states[i] != last_solution_.states[i] || point.inputs[i] != last_solution_.inputs[i]) return false;
  return true;
}

}  // namespace turboadmm::detail
