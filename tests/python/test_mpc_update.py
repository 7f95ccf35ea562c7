"""A control step from Python: update() with new parameters, the shift, and shifted duals."""
import numpy as np
import pytest

import turboadmm


def _next_step(problem, solution):
    guess = turboadmm.shift_trajectory(problem, solution)
    x0 = [states[:, 0].copy() for states in guess.states]
    refs = []
    for agent in problem.agents:
        r = np.array(agent.reference)
        r[:, :-1] = r[:, 1:]
        refs.append(r)
    return guess, x0, refs


def test_update_solves_what_a_fresh_setup_solves(crossing4):
    solver = turboadmm.Solver("turbo")
    solver.setup(crossing4)
    first = solver.solve()
    assert first.solved
    guess, x0, refs = _next_step(solver.problem, first.trajectory)
    solver.update(x0=x0, reference=refs)
    updated = solver.solve(guess)
    fresh = turboadmm.Solver("turbo")
    fresh.setup(solver.problem)
    reference = fresh.solve(guess)
    assert updated.solved and reference.solved
    for a, b in zip(updated.trajectory.states, reference.trajectory.states):
        np.testing.assert_allclose(a, b, atol=1e-8)
    np.testing.assert_array_equal(updated.trajectory.states[0][:, 0], x0[0])


def test_shifted_duals_take_fewer_iterations(crossing4):
    solver = turboadmm.Solver("turbo")
    solver.setup(crossing4)
    last = solver.solve()
    guess, x0, refs = _next_step(solver.problem, last.trajectory)
    solver.update(x0=x0, reference=refs)
    cold = solver.solve(guess, duals=turboadmm.DualStart.Zero)
    solver.update(x0=x0, reference=refs)
    # The duals of the cold solve are this step's own: as they are, not shifted.
    warm = solver.solve(guess, duals=turboadmm.DualStart.Previous)
    assert cold.solved and warm.solved
    assert warm.admm[0].iterations < cold.admm[0].iterations
    assert warm.objective == pytest.approx(cold.objective, rel=1e-3)


def test_bad_update_raises_and_changes_nothing(crossing4):
    solver = turboadmm.Solver("turbo")
    with pytest.raises(turboadmm.InvalidInputError, match="before a successful setup"):
        solver.update(x0=[])
    solver.setup(crossing4)
    x0 = [np.array(a.x0) for a in crossing4.agents]
    x0[2] = x0[1].copy()
    with pytest.raises(turboadmm.InvalidInputError, match=r"parameters.x0\[2\]: infeasible start"):
        solver.update(x0=x0)
    np.testing.assert_array_equal(solver.problem.agents[2].x0, crossing4.agents[2].x0)
    with pytest.raises(turboadmm.InvalidInputError, match="expected 4 entries"):
        solver.update(x0=[np.zeros(2)] * 4)
