"""Figures of a solve: trajectories, an animation (GIF), ADMM residuals and phase timings.

Every function draws on its own matplotlib Figure with the Agg canvas (no pyplot, no
display, no global backend switch) and returns it; pass `path` to also save it.
Positions are drawn in their first two coordinates (C x, projected on x-y in 3D).

This module imports nothing from the compiled package, so that scripts/plot_trajectories.py
can load it from the source tree to draw from JSON files alone.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle

PathLike = Union[str, "os.PathLike[str]"]
_COLORS = [
    "#1f77b4", "#aec7e8", "#ff7f0e", "#ffbb78", "#2ca02c", "#98df8a", "#d62728", "#ff9896", "#9467bd", "#c5b0d5",
    "#8c564b", "#c49c94", "#e377c2", "#f7b6d2", "#7f7f7f", "#c7c7c7", "#bcbd22", "#dbdb8d", "#17becf", "#9edae5",
]  # tab20, spelled out so that colours do not depend on the matplotlib version


@dataclass
class TrajectoryData:
    """What the trajectory figure needs, from a Result or from JSON files."""

    positions: List[np.ndarray]  # per agent, (T+1) × 2
    goals: List[np.ndarray]  # per agent, 2: the reference's last position
    d_safe: float
    closest: Optional[Tuple[int, int, int, float]]  # (i, j, step, distance); None without pairs
    solver: str


def _xy(points: np.ndarray) -> np.ndarray:
    """(k × d_p) → (k × 2): 1-D positions get y = 0, 3-D ones are projected on x-y."""
    points = np.atleast_2d(points)
    if points.shape[1] >= 2:
        return points[:, :2]
    return np.column_stack([points[:, 0], np.zeros(len(points))])


def data_from_result(result: Any) -> TrajectoryData:
    """Positions C x_t of every agent of a turboadmm.Result, goals C r_T and the closest pair."""
    problem = result.problem
    if len(result.trajectory) == 0:
        raise ValueError(f"the result has no trajectory (status {result.status})")
    positions, goals = [], []
    for agent, states in zip(problem.agents, result.trajectory.states):
        positions.append(_xy((agent.C @ states).T))
        goals.append(_xy((agent.C @ agent.reference[:, -1]).reshape(1, -1))[0])
    sep = result.min_separation
    closest = (sep.agent_i, sep.agent_j, sep.step, sep.distance) if sep.step >= 0 else None
    return TrajectoryData(positions, goals, problem.d_safe, closest, result.backend)


def data_from_json(scenario: dict, result: dict) -> TrajectoryData:
    """The same from a scenario file and a `turboadmm solve --json` result (parsed)."""
    if "trajectories" not in result:
        raise ValueError(f"the result has no trajectories (status {result.get('status')})")
    defaults = scenario.get("agent_defaults", {})
    positions, goals = [], []
    for agent, traj in zip(scenario["agents"], result["trajectories"]):
        selector = agent.get("C", defaults.get("C"))
        states = np.asarray(traj["states"], dtype=float)
        reference = np.asarray(agent.get("reference", defaults.get("reference")), dtype=float)
        C = np.asarray(selector, dtype=float) if selector is not None else np.eye(2, states.shape[1])
        positions.append(_xy(states @ C.T))
        goals.append(_xy((C @ reference[-1]).reshape(1, -1))[0])
    sep = result["min_separation"]
    closest = None
    if sep.get("step", -1) >= 0 and sep.get("distance") is not None:
        closest = (sep["agents"][0], sep["agents"][1], sep["step"], sep["distance"])
    return TrajectoryData(positions, goals, result["d_safe"], closest, result.get("solver", "?"))


def _new_figure(size: Tuple[float, float]) -> Figure:
    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def _finish(fig: Figure, path: Optional[PathLike], dpi: int = 130) -> Figure:
    fig.tight_layout()
    if path is not None:
        fig.savefig(os.fspath(path), dpi=dpi)
    return fig


def _limits(data: TrajectoryData) -> Tuple[Tuple[float, float], Tuple[float, float]]:
    """A square window around every position and goal, d_safe of margin."""
    points = np.vstack(data.positions + [np.vstack(data.goals)])
    centre = (points.max(axis=0) + points.min(axis=0)) / 2
    half = (points.max(axis=0) - points.min(axis=0)).max() / 2 + data.d_safe
    return (centre[0] - half, centre[0] + half), (centre[1] - half, centre[1] + half)


def _style_axes(ax, data: TrajectoryData, title: str) -> None:
    xlim, ylim = _limits(data)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.set_title(title, fontsize=10)


def draw_trajectories(ax, data: TrajectoryData) -> None:
    """Paths, starts (circles), goals (squares), final positions (stars), and the discs of
    radius d_safe/2 at the step of closest approach with that pair linked and labelled."""
    step = data.closest[2] if data.closest else None
    for k, (path, goal) in enumerate(zip(data.positions, data.goals)):
        c = _COLORS[k % len(_COLORS)]
        ax.plot(path[:, 0], path[:, 1], "-", color=c, lw=1.5)
        ax.plot(path[0, 0], path[0, 1], "o", color=c, ms=7, mfc="none", mew=2)
        ax.plot(goal[0], goal[1], "s", color=c, ms=7, mfc="none", mew=2)
        ax.plot(path[-1, 0], path[-1, 1], "*", color=c, ms=11)
        ax.plot([path[-1, 0], goal[0]], [path[-1, 1], goal[1]], ":", color=c, lw=1)
        if step is not None:
            ax.add_patch(Circle(tuple(path[step]), data.d_safe / 2, color=c, alpha=0.25))
    if data.closest:
        i, j, step, distance = data.closest
        pi, pj = data.positions[i][step], data.positions[j][step]
        ax.plot([pi[0], pj[0]], [pi[1], pj[1]], "r-", lw=2.5)
        ax.annotate(f"{distance:.3f} m (agents {i}-{j}, t={step})", tuple((pi + pj) / 2), xytext=(10, 10),
                    textcoords="offset points", color="red", fontsize=9)


def trajectory_figure(data: TrajectoryData, path: Optional[PathLike] = None) -> Figure:
    """The trajectory figure of `data` (see draw_trajectories)."""
    fig = _new_figure((7, 7))
    ax = fig.add_subplot()
    draw_trajectories(ax, data)
    where = f"discs of radius d_safe/2 at t = {data.closest[2]}, the step of closest approach" if data.closest else ""
    _style_axes(ax, data, f"{len(data.positions)} agents, solver {data.solver}: o start, □ goal, ★ final position\n{where}")
    return _finish(fig, path)


def trajectories(result: Any, path: Optional[PathLike] = None) -> Figure:
    """The trajectory figure of a turboadmm.Result."""
    return trajectory_figure(data_from_result(result), path)


def trajectories_from_files(scenario_path: PathLike, result_path: PathLike, path: Optional[PathLike] = None) -> Figure:
    """The trajectory figure from a scenario file and a `turboadmm solve --json` file."""
    import json

    with open(scenario_path) as s, open(result_path) as r:
        return trajectory_figure(data_from_json(json.load(s), json.load(r)), path)


def _draw_frame(ax, data: TrajectoryData, t: int) -> None:
    ax.clear()
    for k, (path, goal) in enumerate(zip(data.positions, data.goals)):
        c = _COLORS[k % len(_COLORS)]
        ax.plot(path[: t + 1, 0], path[: t + 1, 1], "-", color=c, lw=1.2)
        ax.plot(goal[0], goal[1], "s", color=c, ms=6, mfc="none", mew=1.5)
        ax.add_patch(Circle(tuple(path[t]), data.d_safe / 2, color=c, alpha=0.35))
        ax.plot(path[t, 0], path[t, 1], "o", color=c, ms=4)
    gap = min((np.linalg.norm(a[t] - b[t]) for n, a in enumerate(data.positions) for b in data.positions[n + 1:]),
              default=float("inf"))
    _style_axes(ax, data, f"t = {t}: closest pair {gap:.3f} m (discs of radius d_safe/2)")


def animate(result: Any, path: PathLike, fps: int = 5, dpi: int = 80) -> None:
    """A GIF of the solution, one frame per step (PillowWriter)."""
    data = data_from_result(result)
    fig = _new_figure((6, 6))
    ax = fig.add_subplot()
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, os.fspath(path), dpi):
        for t in range(len(data.positions[0])):
            _draw_frame(ax, data, t)
            writer.grab_frame()


def _admm_infos(result: Any) -> Sequence[Any]:
    infos = list(result.admm)
    if not any(len(info.history) for info in infos):
        raise ValueError("no ADMM residual history: solve with an ADMM backend (turbo, hotstart, base) "
                         "and AdmmSettings(record_history=True)")
    return infos


def residuals(result: Any, path: Optional[PathLike] = None) -> Figure:
    """ADMM primal and dual residuals of every SQP iteration, end to end, with their tolerances."""
    fig = _new_figure((8, 4.5))
    ax = fig.add_subplot()
    start = 0
    for k, info in enumerate(_admm_infos(result)):
        steps = np.arange(start, start + len(info.history)) + 1
        primal = np.array([r.primal_residual for r in info.history])
        dual = np.array([r.dual_residual for r in info.history])
        tiny = 1e-16  # zero residuals (exact consensus) on a log axis
        ax.semilogy(steps, np.maximum(primal, tiny), "-", color="C0", lw=1.2, label="primal ‖Cx − w‖∞" if k == 0 else None)
        ax.semilogy(steps, np.maximum(dual, tiny), "-", color="C1", lw=1.2, label="dual ρ‖w − w⁻‖∞" if k == 0 else None)
        if len(steps):
            ax.hlines([info.primal_tolerance], steps[0], steps[-1], colors="C0", linestyles=":", lw=1)
            ax.hlines([info.dual_tolerance], steps[0], steps[-1], colors="C1", linestyles=":", lw=1)
        ax.axvline(start + 0.5, color="grey", lw=0.8, ls="--")
        ax.text(start + 1, 1.0, str(k + 1), transform=ax.get_xaxis_transform(), fontsize=8, va="top")
        start += len(info.history)
    ax.set_xlabel("ADMM iteration, all SQP iterations end to end (dashed: start of SQP iteration k)")
    ax.set_ylabel("residual")
    ax.set_title(f"{result.backend}: ADMM residuals (dotted: tolerances)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return _finish(fig, path)


def _phase_times(result: Any) -> Tuple[List[str], np.ndarray]:
    """Per SQP iteration (rows), the phases of the QP call in ms (columns) and their names."""
    wall = np.array([it.qp_wall_time_s for it in result.history])
    if len(result.admm) == len(result.history) and len(result.admm):
        names = ["agent QPs", "pair projections", "residuals"]
        parts = np.array([[a.agent_time_s, a.pair_time_s, a.residual_time_s] for a in result.admm])
    else:
        names = ["QP setup", "QP solve"]
        parts = np.array([[it.qp.setup_time_s, it.qp.solve_time_s] for it in result.history]).reshape(-1, 2)
    other = np.maximum(wall - parts.sum(axis=1), 0.0)
    return names + ["other (assembly, copies)"], 1e3 * np.column_stack([parts, other])


def timings(result: Any, path: Optional[PathLike] = None) -> Figure:
    """Left: each SQP iteration's QP call split into its phases. Right: the whole solve."""
    names, ms = _phase_times(result)
    fig = _new_figure((10, 4.5))
    left, right = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 1]})
    iterations = np.arange(1, len(ms) + 1)
    bottom = np.zeros(len(ms))
    for c, name in enumerate(names):
        left.bar(iterations, ms[:, c], bottom=bottom, label=name, color=f"C{c}")
        bottom += ms[:, c]
    left.set_xlabel("SQP iteration")
    left.set_ylabel("wall time, ms")
    left.set_xticks(iterations)
    left.set_title(f"{result.backend}: QP time per SQP iteration", fontsize=10)
    left.legend(fontsize=8)
    totals = 1e3 * np.array([result.setup_time_s, result.qp_time_s,
                             max(result.solve_time_s - result.setup_time_s - result.qp_time_s, 0.0)])
    bottom = 0.0
    for c, (name, value) in enumerate(zip(["setup", "QPs", "SQP loop"], totals)):
        right.bar([0], [value], bottom=bottom, label=name, color=f"C{c + 4}")
        bottom += value
    right.set_xticks([])
    right.set_title(f"solve: {1e3 * result.solve_time_s:.1f} ms", fontsize=10)
    right.legend(fontsize=8)
    return _finish(fig, path)
