#include "turboadmm/mpc/warm_start.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "sqp/outer_loop_common.hpp"
#include "turboadmm/backends/admm/riccati.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {
namespace {

// The tracking LQR of an agent's model over the whole horizon (H_t = Q, the last Q_T): a tail
// from stage s on uses its stages s..T−1. Agents of one model share it.
class TrackingLqrs {
 public:
  TrackingLqrs(const Problem& problem) : problem_(problem), of_agent_(problem.agents.size()) {
    for (size_t i = 0; i < problem.agents.size(); ++i) of_agent_[i] = find_or_add(problem.agents[i]);
  }
  const RiccatiRecursion& of(int agent) const { return *lqrs_[of_agent_[agent]]; }

 private:
  size_t find_or_add(const AgentModel& a) {
    for (size_t k = 0; k < lqrs_.size(); ++k) {
      const AgentModel& b = problem_.agents[model_agent_[k]];
      if (a.A == b.A && a.B == b.B && a.Q == b.Q && a.R == b.R && a.Q_T == b.Q_T) return k;
    }
    std::vector<Matrix> hessians(problem_.horizon, a.Q);
    hessians.back() = a.Q_T;
    lqrs_.push_back(std::make_unique<RiccatiRecursion>(a.A, a.B, a.R, std::move(hessians)));
    model_agent_.push_back(static_cast<size_t>(&a - problem_.agents.data()));
    return lqrs_.size() - 1;
  }
  const Problem& problem_;
  std::vector<std::unique_ptr<RiccatiRecursion>> lqrs_;
  std::vector<size_t> model_agent_;  // per LQR, an agent of its model
  std::vector<size_t> of_agent_;
};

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
// from the state at `from`, inputs clipped to the box.
void replan_tail(const AgentModel& a, const RiccatiRecursion& lqr, int from, Matrix& states, Matrix& inputs) {
  const int T = lqr.horizon();
  // Column t−1 is h_t = −H_t r_t (½(x − r)ᵀH(x − r) up to a constant); the backward pass from
  // stage from + 1 reads columns from..T−1 only.
  Matrix linear = Matrix::Zero(a.state_dim(), T);
  for (int t = from + 1; t <= T; ++t) linear.col(t - 1).noalias() = -(t == T ? a.Q_T : a.Q) * a.reference.col(t);
  Matrix affine;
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
// d_safe at a re-planned sample. False when there is none.
bool revert_colliding_pair(const Problem& problem, const Trajectory& original, const std::vector<int>& from,
                           std::vector<bool>& replanned, Trajectory& out) {
  const int T = problem.horizon;
  const std::vector<Matrix> positions = positions_of(problem, out);
  for (const AgentPair& pair : problem.pairs) {
    if (!replanned[pair.i] && !replanned[pair.j]) continue;
    const int first = 1 + std::min(replanned[pair.i] ? from[pair.i] : T, replanned[pair.j] ? from[pair.j] : T);
    for (int t = first; t <= T; ++t) {
      if (distance(positions, pair, t) >= problem.d_safe) continue;
      for (const int k : {pair.i, pair.j}) {
        replanned[k] = false;
        out.states[k] = original.states[k];
        out.inputs[k] = original.inputs[k];
      }
      return true;
    }
  }
  return false;
}

}  // namespace

Trajectory replan_free_tails(const Problem& problem, const Trajectory& guess, double contact_distance) {
  if (const std::string e = detail::trajectory_shape_error(problem, guess); !e.empty())
    throw InvalidInputError("guess", e);
  if (!std::isfinite(contact_distance) || contact_distance < 0.0)
    throw InvalidInputError("contact_distance",
                            "expected a finite distance >= 0 (0: 1.1·d_safe), got " + std::to_string(contact_distance));
  const double contact = contact_distance > 0.0 ? contact_distance : 1.1 * problem.d_safe;
  const int N = problem.num_agents(), T = problem.horizon;
  Trajectory out = guess;
  for (int i = 0; i < N; ++i) out.states[i].col(0) = problem.agents[i].x0;
  const Trajectory original = out;
  const std::vector<int> from = last_contacts(problem, positions_of(problem, out), contact);
  const TrackingLqrs lqrs(problem);
  std::vector<bool> replanned(N, false);
  for (int i = 0; i < N; ++i) {
    if (from[i] >= T) continue;
    replan_tail(problem.agents[i], lqrs.of(i), from[i], out.states[i], out.inputs[i]);
    replanned[i] = true;
  }
  // Each round reverts two agents (at most N/2 + 1 rounds).
  while (revert_colliding_pair(problem, original, from, replanned, out)) {
  }
  return out;
}

}  // namespace turboadmm
