"""Every validation error of the C++ layer reaches Python as InvalidInputError with the C++
message (src/problem/validate.cpp, AdmmSettings/SqpSettings::validate, the scenario reader),
and the CLI prints the very same message for the same scenario file."""
import numpy as np
import pytest

import turboadmm
from conftest import run


def _shape_q(p):
    p.agents[1].Q = np.eye(3)


def _nan_a(p):
    p.agents[0].A[0, 1] = np.nan


def _inf_x0(p):
    p.agents[2].x0[0] = np.inf


def _nonsymmetric_q(p):
    p.agents[0].Q[0, 1] = 0.5


def _non_psd_q(p):
    p.agents[0].Q[0, 0] = -1.0


def _non_psd_qt(p):
    p.agents[3].Q_T[1, 1] = -2.0


def _r_not_pd(p):
    p.agents[2].R = np.zeros((2, 2))


def _lower_above_upper(p):
    p.agents[0].x_min[2] = 3.0


def _nan_bound(p):
    p.agents[0].x_max[1] = np.nan


def _u_min_size(p):
    p.agents[0].u_min = np.zeros(3)


def _too_close(p):
    p.agents[1].x0[:2] = p.agents[0].x0[:2] + np.array([0.5, 0.0])


def _reference_shape(p):
    p.agents[3].reference = np.zeros((4, 5))


def _horizon(p):
    p.horizon = 0


def _d_safe(p):
    p.d_safe = -1.0


def _bad_pair(p):
    p.pairs = [(0, 5)]


def _duplicate_pair(p):
    p.pairs = [(0, 1), (0, 1)]


PROBLEM_ERRORS = [
    (_shape_q, "agents[1].Q", "expected 4x4, got 3x3"),
    (_nan_a, "agents[0].A", "entry (0, 1) is nan; all entries must be finite"),
    (_inf_x0, "agents[2].x0", "entry (0, 0) is inf; all entries must be finite"),
    (_nonsymmetric_q, "agents[0].Q", "not symmetric (max |M - M^T| = 0.500000)"),
    (_non_psd_q, "agents[0].Q", "not positive semidefinite (smallest eigenvalue -1.000000)"),
    (_non_psd_qt, "agents[3].Q_T", "not positive semidefinite (smallest eigenvalue -2.000000)"),
    (_r_not_pd, "agents[2].R", "not positive definite (smallest eigenvalue 0.000000)"),
    (_lower_above_upper, "agents[0].x_min", "lower bound 3 > upper bound 2 at entry 2"),
    (_nan_bound, "agents[0].x_max", "entry 1 is NaN"),
    (_u_min_size, "agents[0].u_min", "expected 2 entries, got 3"),
    (_too_close, "agents[1].x0", "infeasible start: agents 0 and 1 start 0.5 m apart, closer than d_safe = 2"),
    (_reference_shape, "agents[3].reference", "expected 4x21, got 4x5"),
    (_horizon, "horizon", "must be >= 1, got 0"),
    (_d_safe, "d_safe", "must be finite and > 0, got -1.000000"),
    (_bad_pair, "pairs[0]", "needs 0 <= i < j < 4, got (0, 5)"),
    (_duplicate_pair, "pairs[1]", "duplicate pair (0, 1)"),
]


@pytest.mark.parametrize("mutate, field, message", PROBLEM_ERRORS, ids=[e[0].__name__[1:] for e in PROBLEM_ERRORS])
def test_problem_errors_carry_the_cpp_message(crossing4, mutate, field, message):
    mutate(crossing4)
    for call in (lambda: turboadmm.validate(crossing4), lambda: turboadmm.solve(crossing4, "osqp"),
                 lambda: turboadmm.Solver("turbo").setup(crossing4)):
        with pytest.raises(turboadmm.InvalidInputError) as error:
            call()
        assert str(error.value) == f"{field}: {message}"
        assert error.value.field == field and isinstance(error.value, ValueError)


# NaN cannot be written to a scenario file, so the CLI check covers the others.
CLI_CASES = [e for e in PROBLEM_ERRORS if e[0] not in (_nan_a, _nan_bound)]
# The reader (format version 2) names the shapes of lists in the file's terms, before validation.
FILE_MESSAGES = {
    _u_min_size: "2 entries (the input dimension m, columns of B) expected, got 3",
    _reference_shape: "21 states (T+1) expected, got 5 (one state per row)",
}


@pytest.mark.parametrize("mutate, field, message", CLI_CASES, ids=[e[0].__name__[1:] for e in CLI_CASES])
def test_scenario_file_errors_match_the_cli(cli, crossing4, tmp_path, mutate, field, message):
    mutate(crossing4)
    path = tmp_path / "bad.json"
    turboadmm.write_scenario_file(crossing4, path)
    with pytest.raises(turboadmm.ParseError) as error:
        turboadmm.read_scenario_file(path)
    assert error.value.field == field and error.value.file == str(path) and error.value.line > 0
    message = FILE_MESSAGES.get(mutate, message)
    assert str(error.value) == f"{path}:{error.value.line} ({field}): {message}"
    cli_run = run([cli, "solve", "-s", path])
    assert cli_run.returncode == 2
    assert cli_run.stderr.strip() == f"error: {error.value}"


def test_empty_problem():
    with pytest.raises(turboadmm.InvalidInputError, match=r"^agents: the problem has no agents$"):
        turboadmm.validate(turboadmm.Problem([], horizon=20, d_safe=2.0))


@pytest.mark.parametrize("text, message", [
    ('{"x": 1}', 'f.json:1 (format): missing required field "format"'),
    ("{ not json", None),
])
def test_bad_scenario_text(text, message):
    with pytest.raises(turboadmm.ParseError) as error:
        turboadmm.read_scenario_json(text, "f.json")
    assert str(error.value).startswith("f.json:1")
    if message:
        assert str(error.value) == message


def test_bad_scenario_files_match_the_cli(cli, tmp_path):
    unknown = tmp_path / "unknown.json"
    text = turboadmm.write_scenario_json(turboadmm.make_crossing(2)).replace('"horizon"', '"horizn"', 1)
    unknown.write_text(text)
    for path in (unknown, tmp_path / "missing.json"):
        with pytest.raises(turboadmm.ParseError) as error:
            turboadmm.read_scenario_file(path)
        cli_run = run([cli, "solve", "-s", path])
        assert cli_run.returncode == 2 and cli_run.stderr.strip() == f"error: {error.value}"
    assert str(error.value) == f"{tmp_path / 'missing.json'}: cannot open scenario file: No such file or directory"


@pytest.mark.parametrize("make, message", [
    (lambda: turboadmm.Solver("turbo", admm=turboadmm.AdmmSettings(rho=-1.0)), "admm.rho: must be finite and > 0"),
    (lambda: turboadmm.Solver("base", admm=turboadmm.AdmmSettings(over_relaxation=2.5)),
     "admm.over_relaxation: must be in (0, 2)"),
    (lambda: turboadmm.Solver("turbo", admm=turboadmm.AdmmSettings(threads=-1)), "admm.threads: must be >= 0 (0: as many as cores are free)"),
    (lambda: turboadmm.Solver("turbo", admm=turboadmm.AdmmSettings(eps_abs=0.0)),
     "admm.eps_abs: eps_abs and eps_rel are both 0"),
    (lambda: turboadmm.Solver("osqp", turboadmm.SqpSettings(max_iterations=0)).setup(turboadmm.make_crossing(2)),
     "sqp.max_iterations: must be >= 1"),
    (lambda: turboadmm.Solver("osqp", turboadmm.SqpSettings(objective_tolerance=0.0)).setup(turboadmm.make_crossing(2)),
     "sqp.objective_tolerance: must be > 0"),
    (lambda: turboadmm.AdmmSettings(max_iterations=0).validate(), "admm.max_iterations: must be >= 1"),
    (lambda: turboadmm.Solver("gurobi"),
     "solver: unknown solver 'gurobi' (known: turbo, hotstart, base, osqp, proxqp, piqp, hpipm, qpoases, mosek)"),
])
def test_bad_settings(make, message):
    with pytest.raises(turboadmm.InvalidInputError) as error:
        make()
    assert str(error.value) == message
