"""Closed-loop MPC figures: files are written, and what they draw is the run's own data."""
import copy
import json

import numpy as np
import pytest

import turboadmm
from turboadmm import plot
from conftest import run, run_python

STEPS = 8
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def problem():
    return turboadmm.make_crossing(4, seed=1)


@pytest.fixture(scope="module")
def mpc(problem):
    return turboadmm.MpcSimulation("turbo", turboadmm.SqpSettings(), turboadmm.MpcSettings(steps=STEPS)).run(problem)


@pytest.fixture(scope="module")
def mpc_json(mpc, problem) -> dict:
    """The same run as the CLI's `mpc --json` writes it (the same C++ writer)."""
    return json.loads(mpc.to_json(problem))


def _positions(problem, mpc):
    """Per agent, (steps+1) × 2: the plant's positions C x, from the run itself."""
    return [(a.C @ x).T[:, :2] for a, x in zip(problem.agents, mpc.executed.states)]


def _paths(figure):
    """The trajectory figure's path lines, one per agent, in agent order."""
    lines = [line for line in figure.axes[0].lines if (line.get_gid() or "").startswith("path-")]
    return [np.asarray(line.get_xydata()) for line in sorted(lines, key=lambda l: int(l.get_gid()[5:]))]


def _line(ax, label_start):
    found = [line for line in ax.get_lines() if line.get_label().startswith(label_start)]
    assert len(found) == 1, [line.get_label() for line in ax.get_lines()]
    return found[0]


def _is_png(path):
    return path.read_bytes()[:8] == PNG and path.stat().st_size > 5000


def test_figures_are_written(mpc, problem, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert plot.mpc_trajectories(mpc, problem, tmp_path / "t.png").axes
    assert plot.mpc_step_times(mpc, tmp_path / "s.png").axes
    plot.mpc_animation(mpc, problem, tmp_path / "a.gif", fps=10, dpi=40)
    assert _is_png(tmp_path / "t.png") and _is_png(tmp_path / "s.png")
    assert (tmp_path / "a.gif").read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_one_line_per_agent_on_the_executed_positions(mpc, problem):
    figure = plot.mpc_trajectories(mpc, problem)
    paths = _paths(figure)
    assert len(paths) == problem.num_agents
    for drawn, executed in zip(paths, _positions(problem, mpc)):
        assert drawn.shape == (STEPS + 1, 2)
        np.testing.assert_allclose(drawn, executed, rtol=0, atol=1e-12)
    labels = figure.axes[0].get_legend_handles_labels()[1]
    assert labels == [a.name for a in problem.agents]


def test_discs_at_the_plants_closest_sample(mpc, problem):
    positions = _positions(problem, mpc)
    gaps = [min(np.linalg.norm(positions[i][t] - positions[j][t]) for i, j in problem.pairs)
            for t in range(STEPS + 1)]
    closest = int(np.argmin(gaps))
    ax = plot.mpc_trajectories(mpc, problem).axes[0]
    assert len(ax.patches) == problem.num_agents
    for disc, path in zip(ax.patches, positions):
        np.testing.assert_allclose(disc.center, path[closest], atol=1e-12)
        assert disc.radius == problem.d_safe / 2
    assert f"t = {closest}, closest approach {min(gaps):.3f} m" in ax.get_title()


def test_sample_zero_can_be_the_closest(mpc_json):
    """The step records start at sample 1: a start closer than every later sample is sample 0."""
    data = plot.mpc_data(mpc_json)
    data.min_separation = float(np.nanmin(data.separation)) / 2
    assert plot._closest_sample(data) == (0, data.min_separation)


def test_histogram_counts_the_warm_steps(mpc):
    figure = plot.mpc_step_times(mpc)
    top, bottom, twin = figure.axes
    assert sum(bar.get_height() for bar in top.patches) == STEPS - 1
    ms = 1e3 * np.array([k.step_time_s for k in mpc.steps])
    assert _line(top, "cold step 0").get_xdata()[0] == pytest.approx(ms[0])
    assert _line(top, "warm median").get_xdata()[0] == pytest.approx(np.median(ms[1:]))
    assert _line(top, "warm p99").get_xdata()[0] == pytest.approx(np.percentile(ms[1:], 99))
    low, high = top.get_xlim()
    assert low < ms.min() and ms.max() < high  # the cold step is in view
    assert f"{STEPS} control steps: fallbacks 0, not solved 0" in top.get_title()
    np.testing.assert_allclose([bar.get_height() for bar in bottom.patches], ms)
    np.testing.assert_array_equal(twin.get_lines()[0].get_ydata(), [k.admm_iterations for k in mpc.steps])


def test_step_times_count_fallbacks_and_use_log_bins_over_decades(mpc_json):
    edited = copy.deepcopy(mpc_json)
    edited["steps"][3].update(status="max_iterations", fallback=True)
    edited["steps"][5]["step_time_s"] = 1e3 * edited["steps"][1]["step_time_s"]
    top, bottom, _ = plot.mpc_step_times(edited).axes
    assert "fallbacks 1, not solved 1" in top.get_title()
    assert top.get_xscale() == "log" and bottom.get_yscale() == "log"
    assert sum(bar.get_height() for bar in top.patches) == STEPS - 1
    red = [bar for bar in bottom.patches if bar.get_facecolor()[:3] == pytest.approx((0.839, 0.153, 0.157), abs=1e-3)]
    assert len(red) == 1 and red[0].get_x() == pytest.approx(3 - red[0].get_width() / 2)


def test_animation_has_a_frame_per_sample(mpc, problem, tmp_path):
    from PIL import Image

    path = tmp_path / "loop.gif"
    plot.mpc_animation(mpc, problem, path, fps=10, dpi=40)
    with Image.open(path) as gif:
        assert gif.n_frames == STEPS + 1


def test_json_gives_the_result_figure(mpc, problem, mpc_json, tmp_path):
    for drawn, executed in zip(_paths(plot.mpc_trajectories(mpc_json)), _positions(problem, mpc)):
        np.testing.assert_allclose(drawn, executed, rtol=0, atol=1e-12)
    from_result, from_json = plot.mpc_data(mpc, problem), plot.mpc_data(mpc_json)
    assert from_json.status == from_result.status == ["solved"] * STEPS
    np.testing.assert_array_equal(from_json.step_time_s, from_result.step_time_s)
    assert not from_json.goals_known  # the JSON has no goals: the final positions stand in
    scenario_file = tmp_path / "s.json"
    turboadmm.write_scenario_file(problem, scenario_file)
    with_scenario = plot.mpc_data(mpc_json, json.loads(scenario_file.read_text()))
    assert with_scenario.goals_known
    np.testing.assert_allclose(np.array(with_scenario.goals), np.array(from_result.goals), atol=1e-12)


def test_cli_json_gives_the_result_lines(cli, mpc, problem, tmp_path):
    out = tmp_path / "run.json"
    completed = run([cli, "mpc", "--agents", 4, "--seed", 1, "--steps", STEPS, "--json", out, "-q"])
    assert completed.returncode == 0, completed.stderr
    paths = _paths(plot.mpc_trajectories(json.loads(out.read_text())))
    assert len(paths) == problem.num_agents
    for drawn, executed in zip(paths, _positions(problem, mpc)):
        np.testing.assert_allclose(drawn, executed, rtol=0, atol=1e-6)


def test_3d_draws_x_y_and_says_so(tmp_path):
    problem = turboadmm.make_scenario("random3d", 3, seed=2)
    mpc = turboadmm.MpcSimulation("turbo", turboadmm.SqpSettings(), turboadmm.MpcSettings(steps=4)).run(problem)
    assert problem.position_dim == 3
    figure = plot.mpc_trajectories(mpc, problem)
    assert "3-D: x-y projection" in figure.axes[0].get_title()
    for drawn, executed in zip(_paths(figure), _positions(problem, mpc)):
        np.testing.assert_allclose(drawn, executed, rtol=0, atol=1e-12)
    scenario_file = tmp_path / "s.json"
    turboadmm.write_scenario_file(problem, scenario_file)
    from_json = plot.mpc_data(json.loads(mpc.to_json(problem)), json.loads(scenario_file.read_text()))
    assert from_json.projected and from_json.goals_known
    for a, b in zip(from_json.positions, _positions(problem, mpc)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_positions_need_the_problem(mpc, mpc_json):
    with pytest.raises(ValueError, match="with its turboadmm.Problem"):
        plot.mpc_trajectories(mpc)
    with pytest.raises(ValueError, match="no executed trajectories"):
        plot.mpc_trajectories({**mpc_json, "executed": []})


def test_plot_mpc_script(repo, mpc, problem, tmp_path):
    result, out = tmp_path / "run.json", tmp_path / "figures"
    result.write_text(mpc.to_json(problem))
    completed = run_python([repo / "scripts" / "plot_mpc.py", result, out, "--animate", "--dpi", 40])
    assert completed.returncode == 0, completed.stderr
    assert _is_png(out / "mpc_trajectories.png") and _is_png(out / "mpc_step_times.png")
    assert (out / "mpc_animation.gif").stat().st_size > 0
    result.write_text(json.dumps({**json.loads(result.read_text()), "executed": []}))
    failed = run_python([repo / "scripts" / "plot_mpc.py", result, tmp_path / "again"])
    assert failed.returncode != 0 and "no executed trajectories" in failed.stderr
