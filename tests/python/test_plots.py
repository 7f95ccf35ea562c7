"""Figures render to files with the Agg canvas and no display."""
import json

import pytest

import turboadmm
from turboadmm import plot
from conftest import run_python

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def turbo_result():
    return turboadmm.solve(turboadmm.make_crossing(4, seed=1), "turbo")


@pytest.fixture(scope="module")
def osqp_result():
    return turboadmm.solve(turboadmm.make_crossing(4, seed=1), "osqp")


def _is_png(path):
    return path.read_bytes()[:8] == PNG and path.stat().st_size > 5000


def test_trajectory_residual_timing_pngs(turbo_result, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    figures = {
        "trajectories.png": plot.trajectories,
        "residuals.png": plot.residuals,
        "timings.png": plot.timings,
    }
    for name, draw in figures.items():
        figure = draw(turbo_result, tmp_path / name)
        assert figure.axes and _is_png(tmp_path / name), name


def test_trajectory_figure_marks_the_closest_pair(turbo_result):
    data = plot.data_from_result(turbo_result)
    sep = turbo_result.min_separation
    assert data.closest == (sep.agent_i, sep.agent_j, sep.step, sep.distance)
    ax = plot.trajectories(turbo_result).axes[0]
    assert len(ax.patches) == 4  # one d_safe/2 disc per agent
    assert any(f"{sep.distance:.3f} m" in t.get_text() for t in ax.texts)


def test_centralized_timings_and_no_residuals(osqp_result, tmp_path):
    plot.timings(osqp_result, tmp_path / "t.png")
    assert _is_png(tmp_path / "t.png")
    with pytest.raises(ValueError, match="no ADMM residual history"):
        plot.residuals(osqp_result)


def test_animation_gif(turbo_result, tmp_path):
    path = tmp_path / "swap.gif"
    plot.animate(turbo_result, path, fps=10, dpi=40)
    data = path.read_bytes()
    assert data[:6] in (b"GIF89a", b"GIF87a")
    from PIL import Image

    with Image.open(path) as gif:
        assert gif.n_frames == turbo_result.problem.horizon + 1


def test_json_figure_equals_result_figure(turbo_result, tmp_path):
    scenario, result = tmp_path / "s.json", tmp_path / "r.json"
    turboadmm.write_scenario_file(turbo_result.problem, scenario)
    result.write_text(turbo_result.to_json())
    from_json = plot.data_from_json(json.loads(scenario.read_text()), json.loads(result.read_text()))
    from_result = plot.data_from_result(turbo_result)
    assert from_json.closest == from_result.closest
    for a, b in zip(from_json.positions, from_result.positions):
        assert abs(a - b).max() < 1e-12


def test_plot_trajectories_script(repo, turbo_result, tmp_path):
    scenario, result, out = tmp_path / "s.json", tmp_path / "r.json", tmp_path / "fig.png"
    turboadmm.write_scenario_file(turbo_result.problem, scenario)
    result.write_text(turbo_result.to_json())
    completed = run_python([repo / "scripts" / "plot_trajectories.py", scenario, result, out])
    assert completed.returncode == 0, completed.stderr
    assert _is_png(out)
    result.write_text(turbo_result.to_json(with_trajectories=False))
    failed = run_python([repo / "scripts" / "plot_trajectories.py", scenario, result, out])
    assert failed.returncode != 0 and "no trajectories" in failed.stderr
