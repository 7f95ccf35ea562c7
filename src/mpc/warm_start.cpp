#include "turboadmm/mpc/warm_start.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "backends/admm/condensing.hpp"
#include "sqp/outer_loop_common.hpp"
#include "turboadmm/backends/admm/riccati.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {
namespace {

bool same_model(const AgentModel& a, const AgentModel& b) {
  return a.A == b.A && a.B == b.B && a.Q == b.Q && a.R == b.R && a.Q_T == b.Q_T;
}

std::vector<Matrix> positions_of(const Problem& problem, const Trajectory& t) {
  std::vector<Matrix> p;
  p.reserve(problem.agents.size());
  for (size_t i = 0; i < problem.agents.size(); ++i) p.push_back(problem.agents[i].C * t.states[i]);
  return p;
}

double distance(const std::vector<Matrix>& p, const AgentPair& pair, int t) {
  return (p[pair.i].col(t) - p[pair.j].col(t)).norm();
}

// Per agent, its last sample (1..T) within `contact` of another agent; 0: none.
std::vector<int> last_contacts(const Problem& problem, const std::vector<Matrix>& positions, double contact) {
  std::vector<int> last(problem.num_agents(), 0);
  for (const AgentPair& pair : problem.pairs)
    for (int t = problem.horizon; t > std::min(last[pair.i], last[pair.j]); --t) {
      if (distance(positions, pair, t) >= contact) continue;
      last[pair.i] = std::max(last[pair.i], t);
      last[pair.j] = std::max(last[pair.j], t);
      break;
    }
  return last;
}

// Columns from+1..T of the agent's states (inputs from..T−1) re-planned by its tracking LQR
// (the whole horizon's recursion: its stages from..T−1) from the state at `from`, inputs clipped.
void replan_tail(const AgentModel& a, const RiccatiRecursion& lqr, int from, Matrix& states, Matrix& inputs) {
  const int T = lqr.horizon();
  Matrix linear, affine;
  detail::tracking_term(a, T, linear);  // the backward pass from stage from + 1 reads columns from..T−1
  lqr.backward(linear, affine, from + 1);
  Vector x = states.col(from), u(a.input_dim());
  for (int t = from; t < T; ++t) {
    lqr.policy(t, x, affine, u);
    u = u.cwiseMax(a.u_min).cwiseMin(a.u_max);
    inputs.col(t) = u;
    x = a.A * x + a.B * u;
    states.col(t + 1) = x;
  }
}

// Reverts to `original` both agents of the first pair, one of them re-planned, closer than
// `contact` at a re-planned sample (a free tail stays free). False when there is none.
// `positions` are out's and follow the revert.
bool revert_contact_pair(const Problem& problem, const Trajectory& original, const std::vector<int>& from,
                         double contact, std::vector<bool>& replanned, Trajectory& out, std::vector<Matrix>& positions) {
  const int T = problem.horizon;
  for (const AgentPair& pair : problem.pairs) {
    if (!replanned[pair.i] && !replanned[pair.j]) continue;
    const int first = 1 + std::min(replanned[pair.i] ? from[pair.i] : T, replanned[pair.j] ? from[pair.j] : T);
    for (int t = first; t <= T; ++t) {
      if (distance(positions, pair, t) >= contact) continue;
      for (const int k : {pair.i, pair.j}) {
        replanned[k] = false;
        out.states[k] = original.states[k];
        out.inputs[k] = original.inputs[k];
        positions[k].noalias() = problem.agents[k].C * out.states[k];
      }
      return true;
    }
  }
  return false;
}

}  // namespace

TailReplanner::TailReplanner(const Problem& structure) : horizon_(structure.horizon) {
  std::vector<size_t> model_agent;  // per LQR, an agent of its model
  for (size_t i = 0; i < structure.agents.size(); ++i) {
    const AgentModel& a = structure.agents[i];
    size_t k = 0;
    while (k < model_agent.size() && !same_model(a, structure.agents[model_agent[k]])) ++k;
    if (k == model_agent.size()) {
      std::vector<Matrix> hessians(static_cast<size_t>(structure.horizon), a.Q);
      hessians.back() = a.Q_T;
      lqrs_.push_back(std::make_unique<RiccatiRecursion>(a.A, a.B, a.R, std::move(hessians)));
      model_agent.push_back(i);
    }
    lqr_of_agent_.push_back(k);
  }
}

TailReplanner::~TailReplanner() = default;
TailReplanner::TailReplanner(TailReplanner&&) noexcept = default;
TailReplanner& TailReplanner::operator=(TailReplanner&&) noexcept = default;

Trajectory TailReplanner::replan(const Problem& problem, const Trajectory& guess, double contact_distance) const {
  if (problem.horizon != horizon_ || problem.agents.size() != lqr_of_agent_.size())
    throw InvalidInputError("problem", "expected the replanner's structure: " + std::to_string(lqr_of_agent_.size()) +
                                           " agents, horizon " + std::to_string(horizon_));
  if (const std::string e = detail::trajectory_shape_error(problem, guess); !e.empty())
    throw InvalidInputError("guess", e);
  if (!std::isfinite(contact_distance) || contact_distance < 0.0)
    throw InvalidInputError("contact_distance", "expected a finite distance >= 0 (0: 1.25 × the largest pair distance), got " +
                                                    std::to_string(contact_distance));
  const double contact = contact_distance > 0.0 ? contact_distance : kTailContactFactor * problem.max_pair_distance();
  const int N = problem.num_agents(), T = problem.horizon;
  Trajectory out = guess;
  for (int i = 0; i < N; ++i) out.states[i].col(0) = problem.agents[i].x0;
  const Trajectory original = out;
  const std::vector<int> from = last_contacts(problem, positions_of(problem, out), contact);
  std::vector<bool> replanned(N, false);
  for (int i = 0; i < N; ++i) {
    if (from[i] >= T) continue;
    replan_tail(problem.agents[i], *lqrs_[lqr_of_agent_[i]], from[i], out.states[i], out.inputs[i]);
    replanned[i] = true;
  }
  // Each round reverts two agents (at most N/2 + 1 rounds).
  std::vector<Matrix> positions = positions_of(problem, out);
  while (revert_contact_pair(problem, original, from, contact, replanned, out, positions)) {
  }
  return out;
}

Trajectory replan_free_tails(const Problem& problem, const Trajectory& guess, double contact_distance) {
  return TailReplanner(problem).replan(problem, guess, contact_distance);
}

}  // namespace turboadmm
