"""A problem built in Python and the CLI on its scenario file give the same solution."""
import json

import numpy as np
import pytest

import turboadmm
from conftest import REPO, run
from turboadmm.models import double_integrator_agent


def _python_built_problem() -> turboadmm.Problem:
    """Five agents built from Python, not a built-in scenario: a pentagon swap."""
    agents = []
    for k in range(5):
        angle = 2 * np.pi * k / 5 + 0.05
        start = (7 * np.cos(angle), 7 * np.sin(angle))
        agents.append(double_integrator_agent(start, (-start[0], -start[1]), 20, name=f"a{k}", position_bound=9.0,
                                              input_weight=0.2 + 0.05 * k))
    return turboadmm.Problem(agents, horizon=20, d_safe=2.0)


@pytest.mark.parametrize("backend", ["turbo", "osqp"])
def test_python_and_cli_agree(cli, tmp_path, backend):
    problem = _python_built_problem()
    scenario, out = tmp_path / "pentagon.json", tmp_path / "out.json"
    turboadmm.write_scenario_file(problem, scenario, "pentagon")
    completed = run([cli, "solve", "-s", scenario, "--solver", backend, "--json", out, "--quiet"])
    assert completed.returncode == 0, completed.stderr
    from_cli = json.loads(out.read_text())

    result = turboadmm.solve(problem, backend)
    assert result.solved and from_cli["status"] == "solved"
    assert from_cli["sqp_iterations"] == result.iterations
    assert abs(from_cli["objective"] - result.objective) <= 1e-9
    for k, agent in enumerate(from_cli["trajectories"]):
        np.testing.assert_allclose(np.array(agent["states"]).T, result.trajectory.states[k], atol=1e-9, rtol=0)
        np.testing.assert_allclose(np.array(agent["inputs"]).T, result.trajectory.inputs[k], atol=1e-9, rtol=0)


def test_cli_scenario_reads_back_in_python(cli, tmp_path):
    path = tmp_path / "c3.json"
    assert run([cli, "scenario", "--agents", "3", "--seed", "2", "--out", path]).returncode == 0
    from_file = turboadmm.read_scenario_file(path)
    built = turboadmm.make_crossing(3, 2)
    for a, b in zip(from_file.agents, built.agents):
        np.testing.assert_array_equal(a.x0, b.x0)
        np.testing.assert_array_equal(a.reference, b.reference)
    assert abs(turboadmm.solve(from_file, "osqp").objective - turboadmm.solve(built, "osqp").objective) < 1e-12
