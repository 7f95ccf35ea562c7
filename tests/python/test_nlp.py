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
