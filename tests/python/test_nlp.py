"""The stationarity gap (turboadmm.nlp): IPOPT on the exact nonconvex problem, and the
independent checks (turboadmm.verify) that the sweep relies on."""
import math

import numpy as np
import pytest

import turboadmm
from turboadmm.nlp import nlp_objective, stationarity_gap
from turboadmm.verify import verify


@pytest.mark.parametrize("family", ["crossing", "corridor", "random3d", "hetero"])
def test_nlp_objective_is_turboadmm_objective(family):
    problem = turboadmm.make_scenario(family, 4, seed=1, options=turboadmm.FamilyOptions(horizon=8))
    rng = np.random.default_rng(0)
    inputs = [rng.normal(size=(a.input_dim, problem.horizon)) for a in problem.agents]
    trajectory = turboadmm.rollout(problem, inputs)
    expected = turboadmm.objective(problem, trajectory)
    assert nlp_objective(problem, trajectory) == pytest.approx(expected, rel=1e-12)
    assert verify(problem, trajectory).objective == pytest.approx(expected, rel=1e-12)


def feasible_perturbation(problem, trajectory):
    """The inputs nudged at random and rolled out: still feasible (checked), no longer optimal."""
    for seed in range(20):
        rng = np.random.default_rng(seed)
        inputs = [u + 0.05 * rng.normal(size=u.shape) for u in trajectory.inputs]
        inputs = [np.clip(u, a.u_min[:, None], a.u_max[:, None]) for u, a in zip(inputs, problem.agents)]
        nudged = turboadmm.rollout(problem, inputs)
        if verify(problem, nudged).ok:
            return nudged
    raise AssertionError("no feasible perturbation found")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gap_is_zero_at_ipopts_point_and_positive_off_it(seed):
    problem = turboadmm.make_crossing(2, seed=seed)
    ours = turboadmm.solve(problem, "turbo")
    assert ours.solved
    first = stationarity_gap(problem, ours.trajectory)
    assert first.success, first.status
    assert first.objective == turboadmm.objective(problem, ours.trajectory)
    assert first.gap < 1e-2  # ours is a point of the same basin, stopped at a 1e-4 objective change
    check = verify(problem, first.trajectory)
    assert check.ok, check.summary()  # IPOPT's point is feasible for the exact problem
    assert check.objective == pytest.approx(first.ipopt_objective, rel=1e-10)
    assert first.ipopt_min_separation >= problem.d_safe - 1e-6

    again = stationarity_gap(problem, first.trajectory)
    assert again.success and abs(again.gap) < 1e-6, again

    nudged = feasible_perturbation(problem, first.trajectory)
    worse = stationarity_gap(problem, nudged)
    assert worse.success and worse.gap > 1e-4, worse


def test_gap_is_nan_when_ipopt_does_not_converge():
    problem = turboadmm.make_crossing(2, seed=0)
    result = stationarity_gap(problem, turboadmm.rest_trajectory(problem), {"max_iter": 1})
    assert not result.success and result.status == "Maximum_Iterations_Exceeded" and math.isnan(result.gap)


def test_gap_prints_nothing(capfd):
    problem = turboadmm.make_crossing(2, seed=1)
    stationarity_gap(problem, turboadmm.rest_trajectory(problem))
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_verify_catches_each_kind_of_failure():
    problem = turboadmm.make_crossing(3, seed=0)
    good = turboadmm.solve(problem, "turbo")
    assert verify(problem, good.trajectory, good.objective).ok

    def broken(edit):
        t = good.trajectory
        states, inputs = [np.array(x) for x in t.states], [np.array(u) for u in t.inputs]
        edit(states, inputs)
        return verify(problem, turboadmm.Trajectory(states, inputs))

    def shift_state(s, u):
        s[1][0, 5] += 0.01
    assert any(f.startswith("dynamics") for f in broken(shift_state).failures)

    def move_x0(s, u):
        s[0][:, 0] += 1e-6
    assert any(f.startswith("x0") for f in broken(move_x0).failures)

    def overspeed(s, u):
        u[2][0, 3] = problem.agents[2].u_max[0] + 0.1
    assert any(f.startswith("boxes") for f in broken(overspeed).failures)

    def collide(s, u):
        s[1][:, :] = s[0]
        u[1][:, :] = u[0]
    failures = broken(collide).failures
    assert any(f.startswith("separation") for f in failures) and not any(f.startswith("dynamics") for f in failures)

    assert any(f.startswith("objective") for f in verify(problem, good.trajectory, good.objective + 1e-3).failures)


# ---------------------------------------------------------------------------------------------
# Baselines (turboadmm.nlp.solve_baseline): IPOPT and FATROP on the exact problem from scratch.
# ---------------------------------------------------------------------------------------------
from turboadmm.nlp import cheap_guess, solve_baseline  # noqa: E402


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
@pytest.mark.parametrize("start", ["reference", "guess"])
def test_baseline_converges_on_crossing2_and_passes_verify(solver, start):
    problem = turboadmm.make_crossing(2, seed=2)
    ours = turboadmm.solve(problem, "turbo")
    assert ours.solved
    b = solve_baseline(problem, solver, start)
    assert b.success and b.verified, (b.status, b.failures)
    check = verify(problem, b.trajectory, b.objective)
    assert check.ok, check.summary()
    assert b.min_clearance >= -1e-6 and b.min_separation >= problem.d_safe - 1e-6
    assert b.objective == pytest.approx(b.solver_objective, rel=1e-10)
    assert b.iterations > 0 and b.build_s > 0 and b.solve_s > 0 and b.graph_s <= b.build_s
    # Seed 2: every start lands in turbo's basin (seed 0 cold FATROP finds another one, +62 %).
    assert b.objective == pytest.approx(ours.objective, rel=1e-2)


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_baseline_that_does_not_converge_is_a_failure(solver):
    problem = turboadmm.make_crossing(2, seed=0)
    b = solve_baseline(problem, solver, "reference", {"max_iter": 1})
    assert not b.success and not b.verified
    assert b.iterations <= 2  # FATROP counts iteration 0 too
    assert "Succe" not in b.status and "SUCCESS" not in b.status, b.status


def test_baseline_over_the_wall_time_cap_is_a_failure():
    problem = turboadmm.make_crossing(2, seed=0)
    b = solve_baseline(problem, "ipopt", "reference", {"max_wall_time": 1e-6})
    assert not b.success and not b.verified, b.status


def radii_problem():
    """Two agents swapping through the origin with radii 0.7 and 1.6 (pair distance 2.3, d_safe 1)."""
    problem = turboadmm.make_crossing(2, seed=1, options=turboadmm.CrossingOptions(d_safe=1.0))
    agents = [problem.agents[0], problem.agents[1]]
    agents[0].radius, agents[1].radius = 0.7, 1.6
    return turboadmm.Problem(agents, problem.horizon, problem.d_safe, problem.pairs)


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_baseline_keeps_the_pair_distance_of_radii(solver):
    problem = radii_problem()
    assert problem.pair_distance(0, 1) == pytest.approx(2.3)
    b = solve_baseline(problem, solver, "guess")
    assert b.verified, (b.status, b.failures)
    p0 = problem.agents[0].C @ b.trajectory.states[0]
    p1 = problem.agents[1].C @ b.trajectory.states[1]
    closest = float(np.min(np.linalg.norm(p0 - p1, axis=0)))
    assert closest >= 2.3 - 1e-6
    assert closest < 2.3 + 1e-3  # the constraint is active: 2.3, not d_safe = 1, is what held them apart


@pytest.mark.parametrize("family", ["crossing", "corridor", "random3d", "hetero"])
def test_cheap_guess_is_collision_free(family):
    problem = turboadmm.make_scenario(family, 4, seed=3)
    guess = cheap_guess(problem)
    check = verify(problem, guess)
    assert check.ok, check.summary()
    assert all(np.array_equal(np.asarray(x), np.asarray(y))
               for x, y in zip(guess.states, turboadmm.rest_trajectory(problem).states))
