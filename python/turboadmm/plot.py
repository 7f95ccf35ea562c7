"""Figures of a solve (trajectories, an animation, ADMM residuals, phase timings) and of a
closed-loop MPC run (executed paths, step times, an animation).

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
from matplotlib.ticker import FuncFormatter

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


def _limits(data: Union[TrajectoryData, "MpcData"]) -> Tuple[Tuple[float, float], Tuple[float, float]]:
    """A square window around every position and goal, d_safe of margin."""
    points = np.vstack(data.positions + [np.vstack(data.goals)])
    centre = (points.max(axis=0) + points.min(axis=0)) / 2
    half = (points.max(axis=0) - points.min(axis=0)).max() / 2 + data.d_safe
    return (centre[0] - half, centre[0] + half), (centre[1] - half, centre[1] + half)


def _style_axes(ax, data: Union[TrajectoryData, "MpcData"], title: str) -> None:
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
    _write_gif(data_from_result(result), _draw_frame, path, fps, dpi)


def _write_gif(data: Any, draw_frame: Any, path: PathLike, fps: int, dpi: int) -> Figure:
    """One frame per sample of `data`, each drawn by draw_frame(ax, data, t), as a GIF."""
    fig = _new_figure((6, 6))
    ax = fig.add_subplot()
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, os.fspath(path), dpi):
        for t in range(len(data.positions[0])):
            draw_frame(ax, data, t)
            writer.grab_frame()
    return fig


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


# --- Closed-loop MPC: the executed paths, the step times, an animation ---------------------

# tab20 with its dark hues first: agents next to each other (by index, and so around the
# crossing circle) never share a hue, as tab20's light/dark neighbours would.
_MPC_COLORS = _COLORS[0::2] + _COLORS[1::2]


def _agent_color(k: int) -> str:
    return _MPC_COLORS[k % len(_MPC_COLORS)]


@dataclass
class MpcData:
    """What the MPC figures need, from a turboadmm.MpcResult or a `turboadmm mpc --json` dict.
    The geometry (positions, goals, names, d_safe) is empty when it cannot be had: an
    MpcResult without its Problem, a JSON file without executed trajectories."""

    positions: List[np.ndarray]  # per agent, (steps+1) × 2: the plant's positions, x-y
    goals: List[np.ndarray]  # per agent, 2; the last executed position when goals_known is False
    goals_known: bool
    names: List[str]
    d_safe: float
    projected: bool  # positions have more than two coordinates (3-D): x-y drawn
    status: List[str]  # per step, lower case as in JSON
    fallback: np.ndarray  # per step, bool
    step_time_s: np.ndarray
    admm_iterations: np.ndarray
    outer_iterations: np.ndarray
    separation: np.ndarray  # per step k, the plant's min separation at sample k+1 (nan: no pairs)
    min_separation: float  # the summary's, over every sample including sample 0 (nan: no pairs)

    @property
    def steps(self) -> int:
        return len(self.status)


def _number(value: Any) -> float:
    """JSON writes non-finite separations (no pairs) as null."""
    return float("nan") if value is None else float(value)


def _step_fields(records: Sequence[Any], get: Any) -> dict:
    """MpcData's per-step fields from records read through get(record, field name)."""
    return dict(
        status=[str(get(k, "status")) for k in records],  # str(turboadmm.Status) is the JSON name
        fallback=np.array([bool(get(k, "fallback")) for k in records], dtype=bool),
        step_time_s=np.array([float(get(k, "step_time_s")) for k in records]),
        admm_iterations=np.array([int(get(k, "admm_iterations")) for k in records]),
        outer_iterations=np.array([int(get(k, "outer_iterations")) for k in records]),
        separation=np.array([_number(get(k, "min_separation")) for k in records]),
    )


def _mpc_from_result(result: Any, problem: Any) -> MpcData:
    positions, goals, names = [], [], []
    if problem is not None and len(result.executed):
        for k, (agent, states) in enumerate(zip(problem.agents, result.executed.states)):
            positions.append(_xy((agent.C @ states).T))
            goals.append(_xy((agent.C @ agent.reference[:, -1]).reshape(1, -1))[0])
            names.append(agent.name or f"agent {k}")
    d_safe = problem.d_safe if problem is not None else float("nan")
    projected = problem is not None and problem.position_dim > 2
    return MpcData(positions, goals, True, names, d_safe, projected,
                   min_separation=_number(result.summary.min_separation), **_step_fields(result.steps, getattr))


def _scenario_selectors(scenario: dict) -> List[Tuple[Optional[np.ndarray], Optional[np.ndarray]]]:
    """Per scenario agent, (C, last reference state), agent_defaults filling what is missing."""
    defaults = scenario.get("agent_defaults", {})
    out = []
    for agent in scenario["agents"]:
        C = agent.get("C", defaults.get("C"))
        reference = agent.get("reference", defaults.get("reference"))
        out.append((None if C is None else np.asarray(C, dtype=float),
                    None if reference is None else np.asarray(reference, dtype=float)[-1]))
    return out


def _mpc_from_json(result: dict, scenario: Optional[dict]) -> MpcData:
    """Without a scenario the positions are the first two state entries (as for the built-in
    families) and the goals unknown: the last executed positions stand in for them."""
    agents = result.get("executed") or []
    selectors = _scenario_selectors(scenario) if scenario else [(None, None)] * len(agents)
    if agents and len(selectors) != len(agents):
        raise ValueError(f"the scenario has {len(selectors)} agents, the MPC JSON {len(agents)}")
    positions, goals, projected = [], [], False
    for agent, (C, last_reference) in zip(agents, selectors):
        states = np.asarray(agent["states"], dtype=float)  # one row per sample
        C = C if C is not None else np.eye(2, states.shape[1])
        projected = projected or C.shape[0] > 2
        positions.append(_xy(states @ C.T))
        goals.append(positions[-1][-1] if last_reference is None else _xy((C @ last_reference).reshape(1, -1))[0])
    known = bool(scenario) and all(r is not None for _, r in selectors)
    names = [a.get("name") or f"agent {k}" for k, a in enumerate(agents)]
    return MpcData(positions, goals, known, names, float(result["d_safe"]), projected,
                   min_separation=_number(result.get("summary", {}).get("min_separation")),
                   **_step_fields(result.get("steps", []), lambda k, f: k[f]))


def mpc_data(result: Any, problem: Any = None) -> MpcData:
    """MpcData of a turboadmm.MpcResult with its turboadmm.Problem, or of the CLI's
    `mpc --json` output, parsed, with problem None or the parsed scenario file."""
    if isinstance(result, dict):
        return _mpc_from_json(result, problem)
    if isinstance(problem, dict):
        raise ValueError("an MpcResult takes its turboadmm.Problem, not a scenario dict")
    return _mpc_from_result(result, problem)


def _mpc_geometry(result: Any, problem: Any) -> MpcData:
    """mpc_data for the figures that draw positions: those must be there."""
    data = mpc_data(result, problem)
    if data.positions:
        return data
    if isinstance(result, dict):
        raise ValueError("the MPC JSON has no executed trajectories")
    if problem is None:
        raise ValueError("an MpcResult is drawn with its turboadmm.Problem (d_safe, positions C x, goals)")
    raise ValueError("the MPC result has no executed trajectory")


def _closest_sample(data: MpcData) -> Optional[Tuple[int, float]]:
    """(sample, distance) of the plant's closest approach, None without pairs. The step records
    hold samples 1 … steps; sample 0 is the closest when the summary's minimum is below theirs."""
    seps = data.separation
    if not len(seps) or np.all(np.isnan(seps)):
        return None
    k = int(np.nanargmin(seps))
    if data.min_separation < seps[k]:  # False for nan
        return 0, data.min_separation
    return k + 1, float(seps[k])


def _goal_marker(data: MpcData) -> str:
    return "★ goal" if data.goals_known else "★ final position (no goals in the JSON)"


def draw_mpc_trajectories(ax, data: MpcData) -> None:
    """Executed paths (labelled by agent, gid path-k), starts (o), goals (★) and the discs of
    radius d_safe/2 at the sample of closest approach."""
    closest = _closest_sample(data)
    for k, (path, goal) in enumerate(zip(data.positions, data.goals)):
        c = _agent_color(k)
        line, = ax.plot(path[:, 0], path[:, 1], "-", color=c, lw=1.5, label=data.names[k])
        line.set_gid(f"path-{k}")
        ax.plot(path[0, 0], path[0, 1], "o", color=c, ms=7, mfc="none", mew=2)
        ax.plot(goal[0], goal[1], "*", color=c, ms=12, mec="black", mew=0.5)
        if closest is not None:
            ax.add_patch(Circle(tuple(path[closest[0]]), data.d_safe / 2, color=c, alpha=0.25))


def mpc_trajectories(result: Any, problem: Any = None, path: Optional[PathLike] = None) -> Figure:
    """The executed closed-loop paths of every agent (see draw_mpc_trajectories)."""
    data = _mpc_geometry(result, problem)
    fig = _new_figure((8, 7))
    ax = fig.add_subplot()
    draw_mpc_trajectories(ax, data)
    closest = _closest_sample(data)
    where = f"discs of radius d_safe/2 at t = {closest[0]}, closest approach {closest[1]:.3f} m" if closest else ""
    plane = " (3-D: x-y projection)" if data.projected else ""
    _style_axes(ax, data, f"closed loop, {len(data.positions)} agents, {data.steps} steps{plane}: "
                          f"o start, {_goal_marker(data)}\n{where}")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1), ncol=1 + len(data.names) // 25)
    return _finish(fig, path)


def _log_scale(values: np.ndarray) -> bool:
    """Whether values span more than a decade (all positive)."""
    return len(values) > 0 and values.min() > 0 and values.max() / values.min() > 10


def _plain_log_labels(axis) -> None:
    """Log-axis labels as 0.3, 2, 5 rather than 3×10⁻¹: minor ticks at 2, 3 and 5 only."""
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if f"{v:.0e}"[0] in "235" else ""))


def _draw_step_histogram(ax, data: MpcData) -> None:
    ms = 1e3 * data.step_time_s
    warm = ms[1:]
    log = _log_scale(ms)  # the whole range, cold step included, decides the axis
    if log:
        ax.set_xscale("log")
        _plain_log_labels(ax.xaxis)
    if len(warm):
        count = int(np.clip(2 * np.sqrt(len(warm)), 5, 40))
        low, high = warm.min(), warm.max()
        if high == low:  # one distinct time: one bin around it
            low, high = 0.9 * low, 1.1 * high + 1e-9
        bins = np.geomspace(low, high, count + 1) if log else np.linspace(low, high, count + 1)
        ax.hist(warm, bins=bins, color="#1f77b4", alpha=0.8, label=f"warm steps (≥ 1): {len(warm)}")
        median, p99 = np.median(warm), np.percentile(warm, 99)
        ax.axvline(median, color="#2ca02c", lw=2, label=f"warm median {median:.3g} ms")
        ax.axvline(p99, color="#ff7f0e", lw=2, ls="--", label=f"warm p99 {p99:.3g} ms")
    else:
        ax.text(0.5, 0.5, "no warm steps", transform=ax.transAxes, ha="center")
    if len(ms):
        ax.axvline(ms[0], color="#d62728", lw=2, ls=":", label=f"cold step 0: {ms[0]:.3g} ms")  # widens the x range
    ax.set_xlabel("step time (update + solve), ms")
    ax.set_ylabel("steps")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def _draw_step_series(ax, data: MpcData) -> None:
    """Step time per step as bars, solved or not (fallbacks hatched); iterations on a twin axis."""
    steps = np.arange(data.steps)
    solved = np.array([s == "solved" for s in data.status], dtype=bool)
    ms = 1e3 * data.step_time_s
    ax.bar(steps[solved], ms[solved], color="#1f77b4", label="solved")
    if not solved.all():  # an empty bar set would still take a (mis-coloured) legend entry
        ax.bar(steps[~solved], ms[~solved], color="#d62728", label="not solved")
    if data.fallback.any():
        ax.bar(steps[data.fallback], ms[data.fallback], fill=False, hatch="//", edgecolor="black", label="fallback")
    if _log_scale(ms):
        ax.set_yscale("log")
        _plain_log_labels(ax.yaxis)
    ax.set_xlabel("control step")
    ax.set_ylabel("step time, ms")
    ax.grid(True, axis="y", alpha=0.3)
    twin = ax.twinx()
    # The SQP outer loop records no ADMM iterations (0): its SQP iterations stand in.
    use_admm = data.admm_iterations.any() or not data.outer_iterations.any()
    counts, name = (data.admm_iterations, "ADMM iterations") if use_admm else (data.outer_iterations, "SQP iterations")
    twin.plot(steps, counts, "k.-", lw=1, ms=4, label=name)
    twin.set_ylabel(name)
    handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    ax.legend(handles, [h.get_label() for h in handles], fontsize=8, loc="upper right")


def mpc_step_times(result: Any, path: Optional[PathLike] = None) -> Figure:
    """Top: histogram of the warm steps' times (steps ≥ 1) with the cold step 0, the warm median
    and p99 marked. Bottom: time per step coloured by status, iterations on a twin axis."""
    data = mpc_data(result)
    fig = _new_figure((8, 8))
    top, bottom = fig.subplots(2, 1)
    _draw_step_histogram(top, data)
    _draw_step_series(bottom, data)
    unsolved = sum(s != "solved" for s in data.status)
    top.set_title(f"{data.steps} control steps: fallbacks {int(data.fallback.sum())}, not solved {unsolved}",
                  fontsize=10)
    return _finish(fig, path)


def _step_label(data: MpcData, t: int) -> str:
    """Frame t shows sample t, from which step t solves (the last sample has no step)."""
    if t >= data.steps:
        return f"t = {t}: end"
    return f"t = {t}, step {t}: {data.status[t]}" + (", fallback" if data.fallback[t] else "")


def _draw_mpc_frame(ax, data: MpcData, t: int) -> None:
    ax.clear()
    for k, (path, goal) in enumerate(zip(data.positions, data.goals)):
        c = _agent_color(k)
        ax.plot(path[: t + 1, 0], path[: t + 1, 1], "-", color=c, lw=1.2)
        ax.plot(goal[0], goal[1], "*", color=c, ms=10, mec="black", mew=0.5)
        ax.add_patch(Circle(tuple(path[t]), data.d_safe / 2, color=c, alpha=0.35))
        ax.plot(path[t, 0], path[t, 1], "o", color=c, ms=4)
    _style_axes(ax, data, f"{_step_label(data, t)} (of {data.steps} steps)\n"
                          f"discs of radius d_safe/2, {_goal_marker(data)}")


def mpc_animation(result: Any, problem: Any, path: PathLike, fps: int = 5, dpi: int = 80) -> Figure:
    """A GIF (PillowWriter) of the executed closed loop, one frame per sample: steps + 1."""
    return _write_gif(_mpc_geometry(result, problem), _draw_mpc_frame, path, fps, dpi)
