"""Figures render to files with the Agg canvas and no display."""
import json

import numpy as np
import pytest

import turboadmm
from turboadmm import plot
from matplotlib.colors import to_hex

from conftest import run, run_python
from plot_checks import boxes_overlap, by_gid, legend, legend_labels, path_colors, start_label_boxes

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
    """The pair is linked at its step; its numbers (distance, required r_i + r_j, clearance) are in
    the marker legend, outside the axes, not written over the paths."""
    data = plot.data_from_result(turbo_result)
    sep = turbo_result.min_separation
    assert data.closest == (sep.agent_i, sep.agent_j, sep.step, sep.distance)
    figure = plot.trajectories(turbo_result)
    ax = figure.axes[0]
    assert len(ax.patches) == 4  # one disc per agent
    assert not ax.texts
    text = [t for t in legend_labels(figure, "marker-legend") if t.startswith("closest")]
    assert text == [f"closest: agents {sep.agent_i}-{sep.agent_j}, t = {sep.step}\n"
                    f"{sep.distance:.3f} m, needs {sep.required:.3f} m\nclearance {sep.clearance:+.3f} m"]
    pair, = [line for line in ax.lines if line.get_gid() == "closest-pair"]
    positions = [data.positions[sep.agent_i][sep.step], data.positions[sep.agent_j][sep.step]]
    np.testing.assert_allclose(pair.get_xydata(), positions, atol=1e-12)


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


# --- Reading at a glance: legends, labels, colours, markers, radii, 3-D -----------------------


def _from_starts(starts, d_safe=2.0, radii=()):
    """TrajectoryData of agents going from `starts` towards the origin, drawn without a solve:
    these figure tests need geometry only."""
    positions = [np.linspace(s, 0.1 * s, 11) for s in np.asarray(starts, dtype=float)]
    gap = float(np.linalg.norm(positions[0][-1] - positions[1][-1]))
    return plot.TrajectoryData(positions, [p[-1] for p in positions], d_safe, (0, 1, 10, gap), "test", list(radii))


def _ring(n, radius):
    """Starts on a circle, as crossing-n's."""
    angles = 2 * np.pi * np.arange(n) / n
    return np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])


def _grid(n, width, spacing):
    return np.array([[spacing * (k % width), spacing * (k // width)] for k in range(n)], dtype=float)


def test_a_legend_names_every_agent_up_to_twelve(turbo_result):
    figure = plot.trajectories(turbo_result)
    assert legend_labels(figure, "agent-legend") == [a.name for a in turbo_result.problem.agents]
    assert legend(figure, "agent-legend").get_title().get_text() == "agents"
    assert not plot.start_labels(figure.axes[0])
    twelve = plot.trajectory_figure(_from_starts(_ring(12, 9)))
    assert len(legend_labels(twelve, "agent-legend")) == 12 and not plot.start_labels(twelve.axes[0])


def test_many_agents_get_index_labels_at_their_starts():
    data = _from_starts(_ring(20, 9))
    figure = plot.trajectory_figure(data)
    ax = figure.axes[0]
    assert legend(figure, "agent-legend") is None
    labels, boxes = start_label_boxes(figure, ax)
    assert [t.get_text() for t in labels] == [str(k) for k in range(20)]  # a ring of 9 m: room for all
    for k, label in enumerate(labels):
        np.testing.assert_allclose(label.xy, data.positions[k][0])
        offset = np.array(label.xyann)  # away from the centroid (the circle's centre)
        assert offset @ data.positions[k][0][:2] > 0.9 * np.linalg.norm(offset) * np.linalg.norm(data.positions[k][0])
    assert not boxes_overlap(boxes)


def test_start_labels_that_would_collide_are_left_out(tmp_path):
    """20 starts on a ring and 20 packed 0.25 m apart: the packed ones' labels meet; each that
    would overlap an earlier one is left out, in agent order."""
    starts = np.vstack([_ring(20, 9), _grid(20, 5, 0.25) + [3.0, 3.0]])
    figure = plot.trajectory_figure(_from_starts(starts, d_safe=0.2), tmp_path / "dense.png")
    labels, boxes = start_label_boxes(figure, figure.axes[0])
    kept = [int(t.get_text()) for t in labels]
    assert kept[:20] == list(range(20)) and 20 < len(kept) < 40
    assert not boxes_overlap(boxes)
    assert _is_png(tmp_path / "dense.png")


def _perceptual(a, b):
    """CIELAB distance, lightness at half weight (a light and a dark shade of one hue are close)."""
    lab = plot._lab([to_hex(a), to_hex(b)])
    return float(np.linalg.norm((lab[0] - lab[1]) * [0.5, 1, 1]))


def test_consecutive_agents_get_distant_colours():
    """tab20 in its own order gave agents k and k+1 a dark and a light shade of one hue (RGB
    distance 0.36 for the purples, agents 8 and 9)."""
    data = _from_starts(_ring(10, 9))
    colors = path_colors(plot.trajectory_figure(data).axes[0])
    for k in range(9):
        assert np.linalg.norm(colors[k] - colors[k + 1]) > 0.4, k
    starts = [p[0] for p in data.positions]
    assert plot.agent_colors(starts, data.radii) == plot.agent_colors(starts, data.radii)  # deterministic


def test_agents_starting_close_get_distant_colours():
    """A 4 × 3 grid of starts 1.5 m apart, radius 1: neighbours within 2 × (r_i + r_j) = 4 m,
    not only k ± 1, are far apart in colour (the palette in index order: 25 at least)."""
    grid = _grid(12, 4, 1.5)
    colors = path_colors(plot.trajectory_figure(_from_starts(grid + [0, 10])).axes[0])
    near = [(i, j) for i in range(12) for j in range(i + 1, 12) if np.linalg.norm(grid[i] - grid[j]) < 4.0]
    assert len(near) > 2 * 11
    assert min(_perceptual(colors[i], colors[j]) for i, j in near) > 35
    assert min(np.linalg.norm(colors[i] - colors[j]) for i, j in near) > 0.25


def test_no_two_nearby_agents_share_a_colour():
    """Up to 20 agents (the palette) no colour repeats; beyond, never between neighbours."""
    for n, width, spacing in ((20, 5, 1.5), (30, 6, 2.0), (45, 9, 2.0)):
        grid = _grid(n, width, spacing)
        colors = [tuple(c) for c in path_colors(plot.trajectory_figure(_from_starts(grid + [0, 10])).axes[0])]
        assert len(set(colors)) == min(n, len(plot.PALETTE)), n
        near = [(i, j) for i in range(n) for j in range(i + 1, n)
                if j == i + 1 or np.linalg.norm(grid[i] - grid[j]) < 4.0]
        assert all(colors[i] != colors[j] for i, j in near), n


def test_start_goal_and_final_markers_differ(turbo_result):
    figure = plot.trajectories(turbo_result)
    ax = figure.axes[0]
    kinds = {kind: by_gid(ax, kind) for kind in ("start", "goal", "final")}
    assert all(len(found) == 4 for found in kinds.values())
    shapes = {kind: {line.get_marker() for line in found.values()} for kind, found in kinds.items()}
    assert shapes == {"start": {"o"}, "goal": {"s"}, "final": {"*"}}
    assert all(line.get_markerfacecolor() == "none" for line in kinds["goal"].values())  # hollow
    assert all(line.get_markerfacecolor() != "none" for line in kinds["start"].values())  # filled
    markers = legend(figure, "marker-legend")
    assert [t.get_text() for t in markers.get_texts()][:3] == ["start", "goal", "final position"]
    assert [h.get_marker() for h in markers.legend_handles[:3]] == ["o", "s", "*"]


@pytest.fixture(scope="module")
def sized_result():
    """crossing-4 with agents of their own radii (two set, two at d_safe / 2 = 1)."""
    problem = turboadmm.make_crossing(4, seed=1)
    problem.agents[0].radius = 0.5
    problem.agents[2].radius = 1.5
    return turboadmm.solve(problem, "turbo")


def test_discs_have_each_agents_own_radius(sized_result):
    problem, sep = sized_result.problem, sized_result.min_separation
    figure = plot.trajectories(sized_result)
    discs = by_gid(figure.axes[0], "disc", figure.axes[0].patches)
    radii = [d.get_radius() for d in discs.values()]
    assert radii == [problem.radius(k) for k in range(4)] == [0.5, 1.0, 1.5, 1.0]
    for k, disc in discs.items():
        centre = problem.agents[k].C @ sized_result.trajectory.states[k][:, sep.step]
        np.testing.assert_allclose(disc.center, centre[:2])
    required = problem.pair_distance(sep.agent_i, sep.agent_j)
    assert f"needs {required:.3f} m" in legend_labels(figure, "marker-legend")[-1]


def test_json_radii_from_the_scenario(sized_result, tmp_path):
    """The result JSON has no radii: they come from the scenario file (an agent's, else
    agent_defaults', else d_safe / 2). write_scenario_file does not write them yet."""
    turboadmm.write_scenario_file(sized_result.problem, tmp_path / "s.json")
    scenario = json.loads((tmp_path / "s.json").read_text())
    scenario["agents"][0]["radius"] = 0.5
    scenario["agents"][2]["radius"] = 1.5
    scenario["agent_defaults"] = {"radius": 0.75}
    data = plot.data_from_json(scenario, json.loads(sized_result.to_json()))
    assert data.radii == [0.5, 0.75, 1.5, 0.75]
    del scenario["agent_defaults"]
    assert plot.data_from_json(scenario, json.loads(sized_result.to_json())).radii == [0.5, 1.0, 1.5, 1.0]


def test_legends_and_title_cover_no_axes_and_no_each_other(sized_result):
    figure = plot.trajectories(sized_result)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    boxes = [legend(figure, gid).get_window_extent(renderer) for gid in ("marker-legend", "agent-legend")]
    boxes += [t.get_window_extent(renderer) for t in figure.texts if t.get_text() == figure.get_suptitle()]
    boxes += [ax.get_window_extent(renderer) for ax in figure.axes]
    assert not boxes_overlap(boxes)
    assert all(len(line) <= 60 for line in figure.get_suptitle().splitlines())


@pytest.fixture(scope="module")
def result_3d():
    problem = turboadmm.make_scenario("random3d", 3, seed=2)
    assert problem.position_dim == 3
    return turboadmm.solve(problem, "turbo")


def test_3d_is_drawn_as_two_projections_and_says_so(result_3d, tmp_path):
    figure = plot.trajectories(result_3d, tmp_path / "3d.png")
    top, side = figure.axes
    assert (top.get_title(), side.get_title()) == ("top view: x-y", "side view: x-z")
    assert (side.get_xlabel(), side.get_ylabel()) == ("x, m", "z, m")
    assert "3-D: drawn as x-y and x-z projections" in figure.get_suptitle()
    problem = result_3d.problem
    for ax, plane in ((top, [0, 1]), (side, [0, 2])):
        for k, line in by_gid(ax, "path").items():
            executed = (problem.agents[k].C @ result_3d.trajectory.states[k]).T
            np.testing.assert_allclose(line.get_xydata(), executed[:, plane], atol=1e-12)
        radii = [d.get_radius() for d in by_gid(ax, "disc", ax.patches).values()]
        assert radii == [problem.radius(k) for k in range(3)]
    assert _is_png(tmp_path / "3d.png")
    with pytest.raises(ValueError, match="3-D positions are drawn on 2 axes"):
        one_axes = plot.trajectory_figure(_from_starts(_ring(3, 5))).axes[0]
        plot.draw_trajectories(one_axes, plot.data_from_result(result_3d))


def test_3d_animation_has_both_projections(result_3d, tmp_path):
    plot.animate(result_3d, tmp_path / "3d.gif", fps=10, dpi=30)
    from PIL import Image

    with Image.open(tmp_path / "3d.gif") as gif:
        assert gif.n_frames == result_3d.problem.horizon + 1
        assert gif.size[0] > 1.8 * gif.size[1] - 100  # two square views side by side, legends right


def test_cli_json_and_scenario_file_give_the_figure(cli, tmp_path):
    """`turboadmm solve --json` of a scenario file, drawn from the two files."""
    scenario, out, png = tmp_path / "s.json", tmp_path / "r.json", tmp_path / "fig.png"
    problem = turboadmm.make_crossing(5, seed=3)
    turboadmm.write_scenario_file(problem, scenario)
    completed = run([cli, "solve", "-s", scenario, "--json", out, "--quiet"])
    assert completed.returncode == 0, completed.stderr
    figure = plot.trajectories_from_files(scenario, out, png)
    assert _is_png(png)
    result = json.loads(out.read_text())
    assert legend_labels(figure, "agent-legend") == [a.name for a in problem.agents]
    sep = result["min_separation"]
    assert f"{sep['distance']:.3f} m, needs {sep['required']:.3f} m" in legend_labels(figure, "marker-legend")[-1]
    for k, line in by_gid(figure.axes[0], "path").items():
        np.testing.assert_allclose(line.get_xydata(), np.asarray(result["trajectories"][k]["states"])[:, :2], atol=1e-9)
