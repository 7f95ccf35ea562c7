#pragma once
// The receding-horizon warm start past the shift (problem/parameters.hpp: shift_trajectory).
//
// The shift keeps the previous plan's tail, which a terminal cost one step earlier shaped, and
// guesses its last column (the last input held). Where an agent is clear of the others the new
// plan's tail is its own tracking problem, and it differs from the shifted one: crossing-14 with
// the paper's references, by up to 1.1 m at the last sample and 0.05 m five samples before it.
// ADMM spends some 15 iterations of every control step undoing that (docs/mpc.md). Re-planning
// those free tails by each agent's own LQR gives the solver the tail it would find, where the
// pairs do not act.
//
//   solver.update(ProblemParameters{x0, references});
//   Trajectory guess = replan_free_tails(solver.problem(), shift_trajectory(solver.problem(), plan));
//   solver.solve(guess, DualStart::ShiftedPrevious);

#include "turboadmm/problem/problem.hpp"
#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm {

// `guess` (a shifted plan; any trajectory of the problem's shape) with each agent's free tail
// re-planned for `problem`'s x0 and references: the columns after the agent's last sample within
// `contact_distance` of another agent (0: 1.1·d_safe; its contacts and what leads to them are
// kept) come from the agent's own LQR on its tracking cost (Q, R, Q_T) from the state at that
// sample, inputs clipped to the input box (state boxes are the solver's business). An agent with
// no contact is re-planned from x0. Where two re-planned agents would come closer than d_safe,
// both keep `guess`. Column 0 of every agent becomes its x0. Throws InvalidInputError on a
// trajectory of the wrong shape or a negative / non-finite contact distance.
Trajectory replan_free_tails(const Problem& problem, const Trajectory& guess, double contact_distance = 0.0);

}  // namespace turboadmm
