"""The warm start past the shift from Python: replan_free_tails and MpcSettings.replan_tails."""
import numpy as np
import pytest

import turboadmm


def test_replan_from_rest_keeps_clear_of_contacts_and_follows_the_dynamics(crossing4):
    solver = turboadmm.Solver("turbo")
    solver.setup(crossing4)
    solution = solver.solve()
    assert solution.solved
    shifted = turboadmm.shift_trajectory(crossing4, solution.trajectory)
    refs = []
    for agent in crossing4.agents:
        r = np.array(agent.reference)
        r[:, :-1] = r[:, 1:]
        refs.append(r)
    solver.update(x0=[x[:, 0].copy() for x in shifted.states], reference=refs)  # the next step
    step = solver.problem
    out = turboadmm.replan_free_tails(step, shifted)
    assert turboadmm.dynamics_residual(step, out) < 1e-12
    assert turboadmm.min_separation(step, out).distance >= step.d_safe - 1e-9
    # Some tail moved (the shift's held last input is not the tracking optimum), the start did not.
    moved = max(np.abs(a - b).max() for a, b in zip(out.states, shifted.states))
    assert moved > 1e-3
    for a, b in zip(out.states, shifted.states):
        np.testing.assert_array_equal(a[:, 0], b[:, 0])


def test_replan_rejects_bad_input(crossing4):
    rest = turboadmm.rest_trajectory(crossing4)
    with pytest.raises(turboadmm.InvalidInputError, match="contact_distance"):
        turboadmm.replan_free_tails(crossing4, rest, contact_distance=-1.0)


def test_closed_loop_iterations_with_and_without_the_replan():
    problem = turboadmm.make_crossing(10, seed=2)  # crossing-8 steps are too easy to show it (81 vs 59)
    iterations = {}
    for replan in (False, True):
        settings = turboadmm.MpcSettings(steps=20, replan_tails=replan)
        r = turboadmm.MpcSimulation("turbo", turboadmm.SqpSettings(), settings).run(problem)
        assert r.summary.solved_steps == 20 and r.summary.collisions == 0
        iterations[replan] = sum(s.admm_iterations for s in r.steps if s.step > 0)
    assert 2 * iterations[True] < iterations[False], iterations
