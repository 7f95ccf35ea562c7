"""Closed-loop MPC figures: files are written, and what they draw is the run's own data."""
import copy
import json

import numpy as np
import pytest

import turboadmm
from turboadmm import plot
from conftest import run, run_python
from plot_checks import by_gid, legend, legend_labels, path_colors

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
    gaps = [min((np.linalg.norm(positions[i][t] - positions[j][t]), i, j) for i, j in problem.pairs)
            for t in range(STEPS + 1)]
    closest = int(np.argmin([g[0] for g in gaps]))
    distance, i, j = gaps[closest]
    figure = plot.mpc_trajectories(mpc, problem)
    ax = figure.axes[0]
    assert len(ax.patches) == problem.num_agents
    for k, (disc, path) in enumerate(zip(ax.patches, positions)):
        np.testing.assert_allclose(disc.center, path[closest], atol=1e-12)
        assert disc.radius == problem.radius(k)
    assert f"discs at t = {closest} (closest approach)" in figure.get_suptitle()
    assert legend_labels(figure, "marker-legend")[-1] == (
        f"closest: agents {i}-{j}, t = {closest}\n{distance:.3f} m, needs {problem.pair_distance(i, j):.3f} m\n"
        f"clearance {distance - problem.pair_distance(i, j):+.3f} m")


def test_legends_and_markers(mpc, problem, mpc_json):
    figure = plot.mpc_trajectories(mpc, problem)
    assert legend_labels(figure, "agent-legend") == [a.name for a in problem.agents]
    assert legend_labels(figure, "marker-legend")[:3] == ["start", "goal", "final position"]
    ax = figure.axes[0]
    assert [{line.get_marker() for line in by_gid(ax, kind).values()} for kind in ("start", "goal", "final")] == [
        {"o"}, {"s"}, {"*"}]
    no_goals = plot.mpc_trajectories(mpc_json)  # the JSON alone has no goals: none drawn, the legend says so
    assert not by_gid(no_goals.axes[0], "goal") and len(by_gid(no_goals.axes[0], "final")) == problem.num_agents
    assert legend(no_goals, "marker-legend").get_title().get_text() == "no goals in the JSON"
    assert legend_labels(no_goals, "marker-legend")[:2] == ["start", "final position"]
    colors = path_colors(ax)
    assert all(np.linalg.norm(colors[k] - colors[k + 1]) > 0.4 for k in range(problem.num_agents - 1))


def test_radii_of_the_problem_and_of_the_scenario(tmp_path):
    problem = turboadmm.make_crossing(3, seed=1)
    problem.agents[1].radius = 0.4
    run = turboadmm.MpcSimulation("turbo", turboadmm.SqpSettings(), turboadmm.MpcSettings(steps=3)).run(problem)
    ax = plot.mpc_trajectories(run, problem).axes[0]
    assert [d.get_radius() for d in ax.patches] == [1.0, 0.4, 1.0]
    turboadmm.write_scenario_file(problem, tmp_path / "s.json")
    scenario = json.loads((tmp_path / "s.json").read_text())
    scenario["agents"][1]["radius"] = 0.4  # not written yet by write_scenario_file
    from_json = plot.mpc_data(json.loads(run.to_json(problem)), scenario)
    assert from_json.radii == [1.0, 0.4, 1.0]
    assert plot.mpc_data(json.loads(run.to_json(problem))).radii == [1.0] * 3  # without a scenario: d_safe / 2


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


def test_3d_draws_two_projections_and_says_so(tmp_path):
    """Was: the x-y projection, said in the title. Now x-y and x-z side by side."""
    problem = turboadmm.make_scenario("random3d", 3, seed=2)
    mpc = turboadmm.MpcSimulation("turbo", turboadmm.SqpSettings(), turboadmm.MpcSettings(steps=4)).run(problem)
    assert problem.position_dim == 3
    figure = plot.mpc_trajectories(mpc, problem)
    top, side = figure.axes
    assert (top.get_title(), side.get_title()) == ("top view: x-y", "side view: x-z")
    assert "3-D: drawn as x-y and x-z projections" in figure.get_suptitle()
    executed = [(a.C @ x).T for a, x in zip(problem.agents, mpc.executed.states)]
    for ax, plane in ((top, [0, 1]), (side, [0, 2])):
        for k, line in by_gid(ax, "path").items():
            np.testing.assert_allclose(line.get_xydata(), executed[k][:, plane], rtol=0, atol=1e-12)
        assert len(ax.patches) == problem.num_agents
    scenario_file = tmp_path / "s.json"
    turboadmm.write_scenario_file(problem, scenario_file)
    from_json = plot.mpc_data(json.loads(mpc.to_json(problem)), json.loads(scenario_file.read_text()))
    assert from_json.dim == 3 and from_json.goals_known
    for a, b in zip(from_json.positions, executed):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    path = tmp_path / "3d.gif"
    plot.mpc_animation(mpc, problem, path, fps=10, dpi=30)
    from PIL import Image

    with Image.open(path) as gif:
        assert gif.n_frames == 5 and gif.size[0] > 1.5 * gif.size[1]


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
