"""Scenario families from Python: make_scenario, ScenarioFamily, FamilyOptions and the rest witness."""
import numpy as np
import pytest

import turboadmm
from turboadmm.verify import verify

FAMILIES = ["crossing", "swap", "corridor", "grid", "random3d", "hetero", "swaps", "swaps3d", "warehouse"]


def test_family_names_and_enum_agree():
    assert turboadmm.scenario_family_names() == FAMILIES
    assert [str(f) for f in turboadmm.ScenarioFamily.__members__.values()] == FAMILIES


@pytest.mark.parametrize("family", FAMILIES)
def test_every_family_is_feasible_by_its_rest_witness(family):
    options = turboadmm.FamilyOptions(horizon=12, d_safe=1.5, density=1.5)
    for seed in range(3):
        problem = turboadmm.make_scenario(family, 7, seed, options)
        turboadmm.validate(problem)
        assert problem.num_agents == 7 and problem.horizon == 12 and problem.d_safe == 1.5
        assert problem.position_dim == (3 if family in ("random3d", "swaps3d") else 2)
        assert turboadmm.rest_witness_failure(problem) == ""
        rest = turboadmm.rest_trajectory(problem)
        check = verify(problem, rest)  # the certificate, checked again in numpy
        assert check.ok, check.summary()
        assert check.min_separation >= problem.d_safe


def test_enum_and_name_give_the_same_scenario():
    by_enum = turboadmm.make_scenario(turboadmm.ScenarioFamily.Corridor, 6, seed=4)
    by_name = turboadmm.make_scenario("corridor", 6, seed=4)
    assert turboadmm.write_scenario_json(by_enum) == turboadmm.write_scenario_json(by_name)


def test_seeds_are_deterministic_and_distinct():
    first = turboadmm.write_scenario_json(turboadmm.make_scenario("swap", 8, seed=1))
    assert first == turboadmm.write_scenario_json(turboadmm.make_scenario("swap", 8, seed=1))
    assert first != turboadmm.write_scenario_json(turboadmm.make_scenario("swap", 8, seed=2))


def test_crossing_family_is_make_crossing():
    options = turboadmm.FamilyOptions(horizon=15, d_safe=1.0)
    crossing = turboadmm.make_crossing(5, 3, turboadmm.CrossingOptions(horizon=15, d_safe=1.0))
    assert turboadmm.write_scenario_json(turboadmm.make_scenario("crossing", 5, 3, options)) == \
        turboadmm.write_scenario_json(crossing)


def test_family_options_keywords_and_validation():
    options = turboadmm.FamilyOptions(d_safe=0.5, density=2.0)
    assert options.horizon == 20 and options.dt == 1.0 and options.min_start_spacing == 1.05
    with pytest.raises(AttributeError, match="unknown setting 'densty'"):
        turboadmm.FamilyOptions(densty=2.0)
    with pytest.raises(turboadmm.InvalidInputError) as error:
        turboadmm.make_scenario("grid", 4, 0, turboadmm.FamilyOptions(d_safe=-1.0))
    assert error.value.field == "d_safe"
    with pytest.raises(turboadmm.InvalidInputError) as error:
        turboadmm.make_scenario("spiral", 4)
    assert error.value.field == "family" and "corridor" in str(error.value)
    with pytest.raises(turboadmm.InvalidInputError) as error:
        turboadmm.make_scenario("swap", 1)
    assert error.value.field == "num_agents"


def test_rest_witness_names_what_fails():
    problem = turboadmm.make_scenario("swap", 3, seed=0)
    agents = problem.agents
    agents[1].x0 = np.array(agents[0].x0)  # two agents at the same start
    assert "start" in turboadmm.rest_witness_failure(problem)
    assert not verify(problem, turboadmm.rest_trajectory(problem)).ok
    problem = turboadmm.make_scenario("swap", 3, seed=0)
    problem.agents[2].x0 = problem.agents[2].x0 + np.array([0.0, 0.0, 0.5, 0.0])  # moving: not at rest
    assert "dynamics" in turboadmm.rest_witness_failure(problem)


def test_rest_trajectory_shapes():
    problem = turboadmm.make_scenario("hetero", 6, seed=2, options=turboadmm.FamilyOptions(horizon=9))
    rest = turboadmm.rest_trajectory(problem)
    for agent, x, u in zip(problem.agents, rest.states, rest.inputs):
        assert x.shape == (agent.state_dim, 10) and u.shape == (agent.input_dim, 9)
        np.testing.assert_array_equal(x, np.repeat(agent.x0[:, None], 10, axis=1))
        assert not u.any()
