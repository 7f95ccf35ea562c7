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


def test_closed_loop_from_python_reaches_every_goal(crossing4):
    sim = turboadmm.MpcSimulation("turbo", turboadmm.SqpSettings(), turboadmm.MpcSettings(steps=25))
    r = sim.run(crossing4)
    s = r.summary
    assert s.steps == 25 == len(r.steps) and s.fallbacks == 0 and s.collisions == 0
    assert s.goals_reached == 4
    states = r.executed.states
    assert states[0].shape == (4, 26)
    np.testing.assert_array_equal(states[0][:, 0], crossing4.agents[0].x0)
    a = crossing4.agents[1]
    x, u = r.executed.states[1], r.executed.inputs[1]
    np.testing.assert_allclose(x[:, 1:], a.A @ x[:, :-1] + a.B @ u, atol=1e-12)  # the plant
    assert s.min_separation_between == min(k.between_min_separation for k in r.steps)
    assert "goals reached:    4 / 4" in r.summary_text()
    with pytest.raises(turboadmm.InvalidInputError, match="mpc.steps"):
        turboadmm.MpcSimulation("turbo", turboadmm.SqpSettings(), turboadmm.MpcSettings(steps=0))


def test_mpc_step_observer_goal_event_budget_and_margin_from_python():
    problem = turboadmm.make_crossing(4, seed=0)
    event = turboadmm.MpcGoalEvent(step=3, agent=1, goal=np.zeros(2))
    settings = turboadmm.MpcSettings(steps=30, goal_events=[event], admm_iteration_budget=40, safety_margin=0.1)
    sim = turboadmm.MpcSimulation("turbo", turboadmm.SqpSettings(), settings)
    assert "collision_margin=0.1" in sim.spec
    seen = []
    result = sim.run(problem, observer=lambda record: seen.append(record.step))
    assert seen == list(range(30))
    end = result.executed.states[1][:2, -1]
    assert np.linalg.norm(end) <= settings.goal_tolerance
    assert result.summary.goals_reached == 4 and result.summary.collisions == 0
    assert all(s.admm_iterations <= 40 for s in result.steps[1:])

    stopped = sim.run(problem, observer=lambda r: turboadmm.ObserverAction.Stop if r.step == 2 else None)
    assert len(stopped.steps) == 3 and stopped.summary.interrupted

    def boom(record):
        raise RuntimeError("stop the plant")

    with pytest.raises(RuntimeError, match="stop the plant"):
        sim.run(problem, observer=boom)


def test_between_samples_option_from_python():
    problem = turboadmm.make_crossing(6, seed=1)
    settings = turboadmm.SqpSettings(between_samples=True)
    result = turboadmm.solve(problem, "turbo", settings=settings)
    assert result.solved, result.message
    between = turboadmm.min_separation_between_samples(problem, result.trajectory, subsamples=100)
    assert between.closest.distance >= problem.d_safe - 1e-6
    with pytest.raises(turboadmm.InvalidInputError, match="sqp.between_samples"):
        turboadmm.solve(problem, "turbo", settings=turboadmm.SqpSettings(between_samples=True, outer=turboadmm.OuterLoop.Sqp))
