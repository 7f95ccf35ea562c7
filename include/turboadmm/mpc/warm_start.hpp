#pragma once
// The receding-horizon warm start past the shift (problem/parameters.hpp: shift_trajectory).
//
// The shift keeps the previous plan's tail, which a terminal cost one step earlier shaped, and
// guesses its last column (the last input held). Where an agent is clear of the others the new
// plan's tail is its own tracking problem, and it differs from the shifted one: crossing-14 with
// the paper's references, by up to 1.1 m at the last sample and 0.05 m five samples before it.
// ADMM spends some 15 iterations of every control step undoing that (docs/design.md §8.4).
// Re-planning those free tails by each agent's own LQR gives the solver the tail it would find,
// where the pairs do not act.
//
//   solver.update(ProblemParameters{x0, references});
//   Trajectory guess = replan_free_tails(solver.problem(), shift_trajectory(solver.problem(), plan));
//   solver.solve(guess, DualStart::ShiftedPrevious);
//
// A controller that re-plans at every step keeps a TailReplanner: its LQR gains depend on the
// structure only (A, B, Q, R, Q_T, T).

#include <memory>
#include <vector>

#include "turboadmm/problem/problem.hpp"
#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm {

class RiccatiRecursion;

// The default contact distance, as a multiple of the pair distance: 1.1 left crossing-20's
// agents, 3 m apart at their goals, tails that the next solve pulled apart again (p99 ×2);
// 1.5 leaves them none (docs/design.md §8.4).
constexpr double kTailContactFactor = 1.25;

class TailReplanner {
 public:
  // The tracking LQR of each distinct agent model of `structure` (agents of one model share it).
  explicit TailReplanner(const Problem& structure);
  ~TailReplanner();
  TailReplanner(TailReplanner&&) noexcept;
  TailReplanner& operator=(TailReplanner&&) noexcept;

  // `guess` (a shifted plan; any trajectory of the problem's shape) with each agent's free tail
  // re-planned for `problem`'s x0 and references (`problem`: the structure given to the
  // constructor, any parameters): the columns after the agent's last sample within
  // `contact_distance` of another agent (0: kTailContactFactor × the largest pair distance, d_safe without radii) come from the agent's own
  // LQR on its tracking cost (Q, R, Q_T) from the state at that sample, inputs clipped to the
  // input box (state boxes are the solver's business); an agent with no contact is re-planned
  // from x0. A re-planned tail must stay free: where it comes within the contact distance of
  // another agent, both agents keep `guess`. Column 0 of every agent becomes its x0. Throws
  // InvalidInputError on a problem of another structure, a trajectory of the wrong shape, or a
  // negative / non-finite contact distance.
  Trajectory replan(const Problem& problem, const Trajectory& guess, double contact_distance = 0.0) const;

 private:
  int horizon_ = 0;
  std::vector<std::unique_ptr<RiccatiRecursion>> lqrs_;
  std::vector<size_t> lqr_of_agent_;
};

// TailReplanner(problem).replan(problem, guess, contact_distance): for a single call.
Trajectory replan_free_tails(const Problem& problem, const Trajectory& guess, double contact_distance = 0.0);

}  // namespace turboadmm
