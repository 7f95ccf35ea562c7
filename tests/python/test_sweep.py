"""scripts/sweep.py: a deterministic scenario list covering every family and N band, and an
end-to-end run whose rows are checked by turboadmm.verify."""
import csv
import importlib.util
import sys

import pytest

import turboadmm

from conftest import REPO, run_python


@pytest.fixture(scope="module")
def sweep():
    spec = importlib.util.spec_from_file_location("sweep", REPO / "scripts" / "sweep.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["sweep"] = module
    spec.loader.exec_module(module)
    return module


def test_scenarios_are_deterministic_and_cover_families_and_bands(sweep):
    first = list(sweep.scenarios(504, quick=False, master_seed=11))
    assert first == list(sweep.scenarios(504, quick=False, master_seed=11))
    assert first != list(sweep.scenarios(504, quick=False, master_seed=12))
    assert {s.family for s in first} == set(turboadmm.scenario_family_names()) - set(sweep.NOT_SWEPT)
    for lo, hi in sweep.N_BANDS:
        for family in sweep.FAMILIES:
            assert sum(s.family == family and lo <= s.agents <= hi for s in first) >= 20
    assert min(s.agents for s in first) == 2 and max(s.agents for s in first) == 30
    assert min(s.horizon for s in first) == 10 and max(s.horizon for s in first) == 40
    assert all(0.5 <= s.d_safe <= 3.0 for s in first)
    assert all(s.density == 1.0 for s in first if s.family == "crossing")
    assert len({s.density for s in first}) == len(sweep.DENSITIES)


def test_settings_table_rejects_a_field_that_does_not_exist(sweep):
    with pytest.raises(AttributeError):
        sweep.settings_object(turboadmm.SqpSettings, {"no_such_field": 1})
    admm = sweep.settings_object(turboadmm.AdmmSettings, {"projection": "Exact", "threads": 1})
    assert admm.projection == turboadmm.PairProjection.Exact


def test_a_small_sweep_writes_verified_rows(tmp_path):
    out = tmp_path / "sweep"
    done = run_python([REPO / "scripts" / "sweep.py", "--quick", "--count", "3", "--solvers", "turbo,osqp",
                       "--out", out])
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(f"{out}.csv")))
    assert [(r["run"], r["solver"]) for r in rows] == [(str(k), s) for k in range(3) for s in ("turbo", "osqp")]
    for r in rows:
        if r["status"] == "solved":
            assert r["class"] == ("solved_verified" if r["verified"] == "True" else "solved_fails_check")
        else:
            assert r["class"] == ("false_infeasible" if r["status"] == "primal_infeasible" else r["status"])
        if r["class"] == "solved_verified" and r["solver"] == "turbo":
            # A number, not a bound: today's SQP stopping rule can stop 14% above the local minimum
            # (corridor-4, run 2), which is what the gap is there to show.
            assert r["gap_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level") and float(r["gap"]) > -1e-6
    summary = open(f"{out}.md").read()
    assert "## Solve rate per family" in summary and "| turbo |" in summary


def test_nlp_baseline_rows_are_opt_in_and_small(tmp_path, sweep):
    class Args:
        solvers, outer, quick, nlp_baselines = "turbo", "", True, False
    assert [s.name for s in sweep.chosen_solvers(Args)] == ["turbo"]  # off by default (and in --quick)
    Args.nlp_baselines = True
    chosen = sweep.chosen_solvers(Args)
    assert {s.name for s in chosen} == {"turbo", "ipopt-cold", "ipopt-rest", "fatrop-cold", "fatrop-rest"}
    assert all(s.max_agents <= 8 for s in chosen if s.spec.startswith("nlp:"))
    out = tmp_path / "sweep"
    done = run_python([REPO / "scripts" / "sweep.py", "--quick", "--count", "1", "--solvers", "turbo", "--gap", "none",
                       "--nlp-baselines", "--out", out])
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(f"{out}.csv")))
    assert [r["solver"] for r in rows] == ["turbo", "ipopt-cold", "ipopt-rest", "fatrop-cold", "fatrop-rest"]
    for r in rows[1:]:
        assert r["class"] in ("solved_verified", "nlp_not_converged", "nlp_converged_fails_check"), r
        assert (r["class"] == "solved_verified") == (r["verified"] == "True")
