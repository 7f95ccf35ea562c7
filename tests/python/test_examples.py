"""The examples and the demo run, finish and write their figures where they are told."""
import os
import pathlib
import shutil
import sys

import pytest

from conftest import run, run_python

PY_EXAMPLES = {
    "antipodal_swap.py": ["antipodal_swap.png", "antipodal_swap.gif"],
    "warehouse_grid.py": ["warehouse_grid.png", "warehouse_grid_residuals.png", "warehouse_grid_timings.png"],
    "heterogeneous_agents.py": ["heterogeneous_agents.png"],
}


@pytest.mark.parametrize("name", sorted(PY_EXAMPLES))
def test_python_example(repo, tmp_path, name):
    completed = run_python([repo / "examples" / name, "--out", tmp_path], cwd=tmp_path)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert "status:           solved" in completed.stdout
    for figure in PY_EXAMPLES[name]:
        assert (tmp_path / figure).stat().st_size > 1000, figure


def test_heterogeneous_example_has_mixed_dimensions(repo, tmp_path):
    completed = run_python([repo / "examples" / "heterogeneous_agents.py", "--out", tmp_path])
    assert "robot  n = 2" in completed.stdout and "jerky  n = 6" in completed.stdout


def test_python_m_turboadmm(tmp_path):
    completed = run_python(["-m", "turboadmm", "--agents", "4", "--plot", tmp_path], cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    assert "4 agents" in completed.stdout and "status:           solved" in completed.stdout
    assert (tmp_path / "trajectories.png").exists() and (tmp_path / "residuals.png").exists()


def test_console_script(tmp_path):
    script = pathlib.Path(sys.executable).parent / "turboadmm-demo"
    completed = run([script, "-n", "3", "--solver", "osqp"], cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    assert "solver osqp" in completed.stdout


def test_demo_reports_invalid_input(tmp_path):
    completed = run_python(["-m", "turboadmm", "--agents", "0"], cwd=tmp_path)
    assert completed.returncode == 2 and completed.stderr.startswith("error: ")


def test_cpp_example_against_installed_package(repo, build_dir, tmp_path):
    prefix, build = tmp_path / "prefix", tmp_path / "build"
    steps = [
        ["cmake", "--install", build_dir, "--prefix", prefix],
        ["cmake", "-S", repo / "examples" / "cpp", "-B", build, f"-DCMAKE_PREFIX_PATH={prefix}",
         "-DCMAKE_BUILD_TYPE=Release"],
        ["cmake", "--build", build],
        [build / "swap_example"],
    ]
    for step in steps:
        completed = run(step)
        assert completed.returncode == 0, f"{step}: {completed.stdout}{completed.stderr}"
    assert "status:           solved" in completed.stdout and "relative gap" in completed.stdout
