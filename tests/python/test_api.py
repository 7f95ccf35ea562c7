"""The Python objects mirror the C++ ones: construction, numpy views, settings, enums."""
import numpy as np
import pytest

import turboadmm
from turboadmm.models import double_integrator_agent


def test_crossing_problem_fields(crossing4):
    assert crossing4.num_agents == 4 and crossing4.horizon == 20 and crossing4.d_safe == 2.0
    assert crossing4.pairs == turboadmm.all_pairs(4) == [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    agent = crossing4.agents[0]
    assert (agent.state_dim, agent.input_dim, agent.position_dim) == (4, 2, 2)
    assert agent.reference.shape == (4, 21) and agent.x0.shape == (4,)
    np.testing.assert_array_equal(agent.C, np.eye(2, 4))


def test_arrays_are_views_into_the_problem(crossing4):
    crossing4.agents[1].Q[0, 0] = 7.0
    crossing4.agents[1].x_max = np.full(4, 3.0)
    assert crossing4.agents[1].Q[0, 0] == 7.0
    np.testing.assert_array_equal(crossing4.agents[1].x_max, np.full(4, 3.0))


def test_agent_defaults_unbounded_boxes():
    agent = turboadmm.AgentModel(A=np.eye(2), B=np.eye(2), C=np.eye(2), Q=np.eye(2), R=np.eye(2), Q_T=np.eye(2),
                                 x0=np.zeros(2), reference=np.zeros((2, 6)))
    assert np.all(np.isneginf(agent.x_min)) and np.all(np.isposinf(agent.u_max)) and agent.u_min.shape == (2,)


def test_problem_from_python_agents_and_pairs():
    agents = [double_integrator_agent((0, 0), (5, 0), 10), double_integrator_agent((0, 3), (5, 3), 10)]
    problem = turboadmm.Problem(agents, horizon=10, d_safe=1.0, pairs=[(0, 1)])
    turboadmm.validate(problem)
    problem.agents.append(double_integrator_agent((0, 6), (5, 6), 10))
    problem.pairs = turboadmm.all_pairs(3)
    turboadmm.validate(problem)
    assert problem.num_agents == 3 and len(problem.pairs) == 3


def test_settings_take_keywords_and_keep_cpp_defaults():
    admm = turboadmm.AdmmSettings(rho=2.5, threads=1, projection=turboadmm.PairProjection.Exact)
    assert admm.rho == 2.5 and admm.over_relaxation == 1.8 and admm.eps_abs == 1e-4
    assert admm.variant == turboadmm.AdmmVariant.Turbo and admm.record_history
    assert turboadmm.SqpSettings(max_iterations=7).max_iterations == 7
    assert turboadmm.SqpSettings().objective_tolerance == 1e-4
    with pytest.raises(AttributeError, match="unknown setting 'rhoo'"):
        turboadmm.AdmmSettings(rhoo=1.0)
    with pytest.raises(TypeError):
        turboadmm.SqpSettings(max_iterations="many")


def test_status_and_backends():
    assert str(turboadmm.Status.Solved) == "solved" and str(turboadmm.Status.MaxIterations) == "max_iterations"
    assert turboadmm.backend_names() == ["turbo", "hotstart", "base", "osqp", "proxqp", "piqp", "hpipm", "qpoases", "mosek"]


def test_trajectory_measures(crossing4):
    reference = turboadmm.reference_trajectory(crossing4)
    assert len(reference) == 4 and reference.states[0].shape == (4, 21) and reference.inputs[0].shape == (2, 20)
    rolled = turboadmm.rollout(crossing4, reference.inputs)
    assert turboadmm.dynamics_residual(crossing4, rolled) == 0.0
    assert turboadmm.objective(crossing4, rolled) > 0
    assert turboadmm.min_separation(crossing4, rolled).step >= 0


def test_scenario_json_round_trip(crossing4, tmp_path):
    text = turboadmm.write_scenario_json(crossing4, "c4")
    again = turboadmm.read_scenario_json(text)
    path = tmp_path / "c4.json"
    turboadmm.write_scenario_file(crossing4, path)
    from_file = turboadmm.read_scenario_file(path)
    for problem in (again, from_file):
        assert problem.pairs == crossing4.pairs
        for a, b in zip(problem.agents, crossing4.agents):
            np.testing.assert_array_equal(a.reference, b.reference)
            np.testing.assert_array_equal(a.x_max, b.x_max)


def test_agents_held_from_python_are_never_moved_or_destroyed(crossing4):
    held = crossing4.agents[0]
    extra = double_integrator_agent((0, 9), (5, 9), 20)
    for change in (lambda: crossing4.agents.append(extra), lambda: crossing4.agents.pop(),
                   lambda: crossing4.agents.insert(0, extra), lambda: crossing4.agents.clear(),
                   lambda: crossing4.agents.extend([extra])):
        with pytest.raises(RuntimeError, match=r"agents\[0\] \(or a numpy view of it\) is still held"):
            change()
    with pytest.raises(RuntimeError, match=r"problem.agents.assign: agents\[0\]"):
        crossing4.agents = [extra]
    assert crossing4.num_agents == 4 and held.x0.shape == (4,)  # nothing moved: still valid
    del held
    view = crossing4.agents[2].Q  # a view keeps its agent held too
    with pytest.raises(RuntimeError, match=r"agents\[2\]"):
        crossing4.agents.append(extra)
    del view
    crossing4.agents.append(extra)  # nothing held: the list may grow
    assert crossing4.num_agents == 5
    assert crossing4.agents.pop().x0[1] == 9.0 and crossing4.num_agents == 4


def test_a_viewed_array_keeps_its_shape(crossing4):
    agent = crossing4.agents[1]
    q = agent.Q
    agent.Q = 2.0 * np.eye(4)  # same shape: copied in place, the view sees it
    assert q[0, 0] == 2.0
    with pytest.raises(ValueError, match=r"^Q: cannot change shape from 4x4 to 3x3 while a numpy view"):
        agent.Q = np.eye(3)
    standalone = turboadmm.AgentModel(A=np.eye(2), B=np.eye(2), C=np.eye(2), Q=np.eye(2), R=np.eye(2),
                                      Q_T=np.eye(2), x0=np.zeros(2), reference=np.zeros((2, 6)))
    x0 = standalone.x0
    with pytest.raises(ValueError, match=r"^x0: cannot change shape from 2x1 to 3x1"):
        standalone.x0 = np.zeros(3)
    del x0
    standalone.x0 = np.zeros(3)  # no view left: the array may be resized
    assert standalone.x0.shape == (3,)
    crossing4.agents[3] = crossing4.agents[0]  # element assignment copies, shape-checked
    np.testing.assert_array_equal(crossing4.agents[3].x0, crossing4.agents[0].x0)
