"""Figures of a solve (trajectories, an animation, ADMM residuals, phase timings) and of a
closed-loop MPC run (executed paths, step times, an animation).

Every function draws on its own matplotlib Figure with the Agg canvas (no pyplot, no
display, no global backend switch) and returns it; pass `path` to also save it.

How the trajectory figures read:
- each agent has its own colour, chosen so that agents next to each other (by index, or by
  start: closer than twice their pair distance) get distant colours (agent_colors);
- up to LEGEND_MAX_AGENTS agents a legend names them; beyond, each start carries the agent's
  index, offset away from the starts' centroid, and labels that would collide are left out;
- start = filled circle, goal = hollow square, final position = star; a second legend says so
  and holds the closest pair (distance, the pair's required distance r_i + r_j, clearance),
  drawn at the pair as a black dashed line: no annotation text lies over the paths;
- the discs at the closest approach have each agent's own radius;
- 3-D positions are drawn as two projections side by side, x-y (top view) and x-z (side
  view), and the title says so. Projections rather than a 3-D axes: the discs stay true
  circles of the agent's radius, and distances can be read off both.

- static obstacles are filled grey under everything else, labelled by name when they have
  one: a sphere as a circle, a box as its rectangle, a polytope as the polygon of its
  vertices; in a 3-D projection, a sphere's circle and the hull of a box's or polytope's
  projected vertices.

The drawing is split into layers (obstacles, paths, markers, discs, the closest pair, labels),
each drawn into every view (one per projection plane); a new layer is one more function of
that shape.

This module imports nothing from the compiled package, so that scripts/plot_trajectories.py
can load it from the source tree to draw from JSON files alone.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle
from matplotlib.ticker import FuncFormatter
from matplotlib.transforms import Bbox

PathLike = Union[str, "os.PathLike[str]"]
Closest = Tuple[int, int, int, float]  # (agent i, agent j, step or sample, distance)

LEGEND_MAX_AGENTS = 12  # more agents: index labels at the starts instead of a legend

# --- Colours -------------------------------------------------------------------------------

# Spelled out so that colours do not depend on the matplotlib version: tab10, then ten more
# picked one by one for the largest least distance (_color_distance) to those before.
PALETTE = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
    "#ff1493", "#556b2f", "#b8860b", "#008856", "#1e90ff", "#7b68ee", "#882d17", "#ff4500", "#e68fac", "#c2b280",
)
_DISTINCT = 40.0  # a _color_distance that reads as another colour at a glance


def _lab(colors: Sequence[str]) -> np.ndarray:
    """sRGB hex strings → CIELAB (D65), one row each."""
    rgb = np.array([[int(c[i:i + 2], 16) / 255 for i in (1, 3, 5)] for c in colors])
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    xyz = linear @ np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]).T
    f = xyz / np.array([0.9505, 1.0, 1.089])
    f = np.where(f > 216 / 24389, np.cbrt(f), (24389 / 27 * f + 16) / 116)
    return np.column_stack([116 * f[:, 1] - 16, 500 * (f[:, 0] - f[:, 1]), 200 * (f[:, 1] - f[:, 2])])


def _color_distance(a: np.ndarray, b: np.ndarray) -> float:
    """CIELAB distance with lightness at half weight: a light and a dark shade of one hue
    (tab20's neighbours) count as close."""
    return float(np.linalg.norm((a - b) * np.array([0.5, 1.0, 1.0])))


def _neighbours(starts: Sequence[np.ndarray], radii: Sequence[float]) -> List[List[int]]:
    """Per agent, the agents it is told apart from: k - 1 and k + 1 (legend and labels list
    agents in index order), and those whose starts are closer than twice their pair distance."""
    n = len(starts)
    near: List[List[int]] = [[] for _ in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            close = np.linalg.norm(np.asarray(starts[i]) - np.asarray(starts[j])) < 2 * (radii[i] + radii[j])
            if j == i + 1 or close:
                near[i].append(j)
                near[j].append(i)
    return near


def agent_colors(starts: Sequence[np.ndarray], radii: Sequence[float]) -> List[str]:
    """One PALETTE colour per agent, greedily in index order. Up to len(PALETTE) agents every
    agent has its own colour; beyond, a colour is reused, never by a neighbour (_neighbours)
    while one is free. Among the candidates: the first in palette order at least _DISTINCT
    from every neighbour coloured so far, else the one farthest from them. Deterministic."""
    lab = _lab(PALETTE)
    everything = list(range(len(PALETTE)))
    near = _neighbours(starts, radii)
    chosen: List[int] = []
    for k in range(len(starts)):
        coloured = [chosen[j] for j in near[k] if j < k]
        candidates = ([c for c in everything if c not in chosen]
                      or [c for c in everything if c not in coloured] or everything)

        def gap(c: int) -> float:
            return min((_color_distance(lab[c], lab[other]) for other in coloured), default=np.inf)

        distinct = [c for c in candidates if gap(c) >= _DISTINCT]
        chosen.append(distinct[0] if distinct else max(candidates, key=gap))
    return [PALETTE[c] for c in chosen]


def _colors_of(data: Union["TrajectoryData", "MpcData"]) -> List[str]:
    return agent_colors([p[0] for p in data.positions], data.radii)


# --- What the trajectory figures draw -------------------------------------------------------

def _points(points: np.ndarray) -> np.ndarray:
    """(k × d_p) positions, 1-D ones with y = 0 so that every figure has a plane."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    if points.shape[1] >= 2:
        return points
    return np.column_stack([points[:, 0], np.zeros(len(points))])


@dataclass
class ObstacleOutline:
    """An obstacle as drawn: a sphere's centre and radius, or a box's or polytope's vertices."""

    shape: str  # "sphere", "box" or "polytope"
    name: str = ""
    center: Optional[np.ndarray] = None  # sphere: d
    radius: float = 0.0  # sphere
    vertices: Optional[np.ndarray] = None  # box, polytope: k × d, one point each

    def extent(self) -> np.ndarray:
        """Points whose bounding box holds it (k × d)."""
        if self.shape == "sphere":
            return np.vstack([self.center - self.radius, self.center + self.radius])
        return self.vertices


def outline_of(obstacle: Any) -> ObstacleOutline:
    """The outline of a turboadmm.Obstacle (its own vertices(): nothing computed here)."""
    shape = str(obstacle.shape)
    if shape == "sphere":
        return ObstacleOutline(shape, obstacle.name, _points(np.asarray(obstacle.center).reshape(1, -1))[0],
                               float(obstacle.radius))
    return ObstacleOutline(shape, obstacle.name, vertices=_points(np.asarray(obstacle.vertices()).T))


def outline_from_json(entry: dict) -> ObstacleOutline:
    """The outline of an obstacle of `turboadmm solve --json` ({name, shape, …, vertices})."""
    if entry["shape"] == "sphere":
        return ObstacleOutline("sphere", entry.get("name", ""), _points(np.asarray(entry["center"], dtype=float)
                                                                         .reshape(1, -1))[0], float(entry["radius"]))
    return ObstacleOutline(entry["shape"], entry.get("name", ""), vertices=_points(np.asarray(entry["vertices"], dtype=float)))


@dataclass
class TrajectoryData:
    """What the trajectory figure needs, from a Result or from JSON files."""

    positions: List[np.ndarray]  # per agent, (T+1) × d: all position coordinates (1-D: y = 0)
    goals: List[np.ndarray]  # per agent, d: the reference's last position
    d_safe: float
    closest: Optional[Closest]  # (i, j, step, distance); None without pairs
    solver: str
    radii: List[float] = field(default_factory=list)  # per agent; empty: d_safe / 2 each
    names: List[str] = field(default_factory=list)  # per agent; empty: "agent k"
    pairs: Optional[List[Tuple[int, int]]] = None  # None: every pair
    goals_known: bool = True
    obstacles: List[ObstacleOutline] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.radii = list(self.radii) or [self.d_safe / 2] * len(self.positions)
        self.names = list(self.names) or [f"agent {k}" for k in range(len(self.positions))]

    @property
    def dim(self) -> int:
        """Position coordinates drawn: 2, or 3 (two projections)."""
        return self.positions[0].shape[1] if self.positions else 2


def _result_agents(problem: Any, states: Sequence[np.ndarray]) -> Tuple[list, list, list, list]:
    """Positions C x, goals C r_T, radii and names of a turboadmm.Problem's agents."""
    positions, goals, radii, names = [], [], [], []
    for k, (agent, x) in enumerate(zip(problem.agents, states)):
        positions.append(_points((agent.C @ x).T))
        goals.append(_points((agent.C @ agent.reference[:, -1]).reshape(1, -1))[0])
        radii.append(float(problem.radius(k)))
        names.append(agent.name or f"agent {k}")
    return positions, goals, radii, names


def data_from_result(result: Any) -> TrajectoryData:
    """Positions C x_t of every agent of a turboadmm.Result, goals C r_T, radii and the closest pair."""
    problem = result.problem
    if len(result.trajectory) == 0:
        raise ValueError(f"the result has no trajectory (status {result.status})")
    positions, goals, radii, names = _result_agents(problem, result.trajectory.states)
    sep = result.min_separation
    closest = (sep.agent_i, sep.agent_j, sep.step, sep.distance) if sep.step >= 0 else None
    return TrajectoryData(positions, goals, problem.d_safe, closest, result.backend, radii, names,
                          [tuple(p) for p in problem.pairs], obstacles=[outline_of(o) for o in problem.obstacles])


def _scenario_agents(scenario: dict) -> List[dict]:
    """The scenario file's agents with agent_defaults filling what they leave out."""
    defaults = scenario.get("agent_defaults", {})
    return [{**defaults, **agent} for agent in scenario["agents"]]


def _scenario_radius(agent: dict, d_safe: float) -> float:
    """An agent's radius in a scenario file; none: the problem's d_safe / 2."""
    radius = agent.get("radius")
    return d_safe / 2 if radius is None else float(radius)


def _scenario_pairs(scenario: Optional[dict]) -> Optional[List[Tuple[int, int]]]:
    pairs = (scenario or {}).get("pairs", "all")
    return None if pairs == "all" else [tuple(p) for p in pairs]


def data_from_json(scenario: dict, result: dict) -> TrajectoryData:
    """The same from a scenario file and a `turboadmm solve --json` result (parsed)."""
    if "trajectories" not in result:
        raise ValueError(f"the result has no trajectories (status {result.get('status')})")
    d_safe = float(result["d_safe"])
    positions, goals, radii, names = [], [], [], []
    for k, (agent, traj) in enumerate(zip(_scenario_agents(scenario), result["trajectories"])):
        states = np.asarray(traj["states"], dtype=float)
        reference = np.asarray(agent["reference"], dtype=float)
        C = np.asarray(agent["C"], dtype=float) if agent.get("C") is not None else np.eye(2, states.shape[1])
        positions.append(_points(states @ C.T))
        goals.append(_points((C @ reference[-1]).reshape(1, -1))[0])
        radii.append(_scenario_radius(agent, d_safe))
        names.append(traj.get("name") or agent.get("name") or f"agent {k}")
    sep = result["min_separation"]
    closest = None
    if sep.get("step", -1) >= 0 and sep.get("distance") is not None:
        closest = (sep["agents"][0], sep["agents"][1], sep["step"], sep["distance"])
    return TrajectoryData(positions, goals, d_safe, closest, result.get("solver", "?"), radii, names,
                          _scenario_pairs(scenario), obstacles=[outline_from_json(o) for o in result.get("obstacles", [])])


def _closest_at(data: Union[TrajectoryData, "MpcData"], t: int) -> Optional[Closest]:
    """The pair (of data.pairs, None: all) closest at sample t, by distance."""
    n = len(data.positions)
    pairs = data.pairs if data.pairs is not None else [(i, j) for i in range(n) for j in range(i + 1, n)]
    gaps = [(float(np.linalg.norm(data.positions[i][t] - data.positions[j][t])), i, j) for i, j in pairs]
    if not gaps:
        return None
    distance, i, j = min(gaps)
    return i, j, t, distance


# --- Figures, views and layers ---------------------------------------------------------------

@dataclass
class View:
    """One projection plane of the positions: an Axes and the coordinates it shows."""

    ax: Any
    dims: Tuple[int, int]  # 0 x, 1 y, 2 z

    def xy(self, points: np.ndarray) -> np.ndarray:
        return np.atleast_2d(points)[:, list(self.dims)]


def _planes(dim: int) -> List[Tuple[int, int]]:
    """2-D: the plane itself; 3-D: top view x-y and side view x-z, never a silent projection."""
    return [(0, 1)] if dim <= 2 else [(0, 1), (0, 2)]


def _as_views(axes: Any, dim: int) -> List[View]:
    axes = list(axes) if isinstance(axes, (list, tuple, np.ndarray)) else [axes]
    planes = _planes(dim)
    if len(axes) != len(planes):
        raise ValueError(f"{dim}-D positions are drawn on {len(planes)} axes ({_plane_names(planes)}), got {len(axes)}")
    return [View(ax, plane) for ax, plane in zip(axes, planes)]


def _plane_names(planes: Sequence[Tuple[int, int]]) -> str:
    return " and ".join("xyz"[a] + "-" + "xyz"[b] for a, b in planes)


def _new_figure(size: Tuple[float, float], layout: Optional[str] = None) -> Figure:
    fig = Figure(figsize=size, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _view_figure(dim: int, height: float = 7.0) -> Tuple[Figure, List[View]]:
    """A figure with one square axes per plane and room on the right for the legends
    (constrained layout: figure legends placed "outside" take their own margin)."""
    planes = _planes(dim)
    fig = _new_figure((0.85 * height * len(planes) + 2.6, height), layout="constrained")
    fig.get_layout_engine().set(w_pad=0.1, h_pad=0.1)  # the default cuts the y label of an equal-aspect axes
    axes = fig.subplots(1, len(planes), squeeze=False)[0]
    return fig, [View(ax, plane) for ax, plane in zip(axes, planes)]


def _finish(fig: Figure, path: Optional[PathLike], dpi: int = 130) -> Figure:
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    if path is not None:
        fig.savefig(os.fspath(path), dpi=dpi)
    return fig


def _style_view(view: View, data: Union[TrajectoryData, "MpcData"], three_d: bool) -> None:
    """Equal scales, every view the same size of window (the largest span of any coordinate),
    a margin of the largest radius plus room for the start labels."""
    points = np.vstack(data.positions + ([np.vstack(data.goals)] if data.goals_known else [])
                       + [o.extent() for o in data.obstacles])
    span = (points.max(axis=0) - points.min(axis=0)).max()
    half = span / 2 + max(data.radii) + 0.04 * span
    centre = view.xy((points.max(axis=0) + points.min(axis=0)) / 2)[0]
    view.ax.set_xlim(centre[0] - half, centre[0] + half)
    view.ax.set_ylim(centre[1] - half, centre[1] + half)
    view.ax.set_aspect("equal")
    view.ax.grid(True, alpha=0.3)
    a, b = view.dims
    view.ax.set_xlabel(f"{'xyz'[a]}, m")
    view.ax.set_ylabel(f"{'xyz'[b]}, m")
    if three_d:
        view.ax.set_title({(0, 1): "top view: x-y", (0, 2): "side view: x-z"}[view.dims], fontsize=9)


# Marker styles, shared by the drawing and the legend; start, goal and final differ in shape
# and fill so that they can be told apart in any colour.
_MARKERS = {
    "start": dict(marker="o", ms=7, mec="black", mew=0.6, ls="none"),
    "goal": dict(marker="s", ms=10, mfc="none", mew=2, ls="none"),
    "final": dict(marker="*", ms=13, mec="black", mew=0.6, ls="none"),
    "now": dict(marker="o", ms=4, ls="none"),
}
_MARKER_LABELS = {"start": "start", "goal": "goal", "final": "final position", "now": "position (disc: radius)"}
_PAIR_LINE = dict(color="black", lw=2, ls="--")


def _mark(view: View, point: np.ndarray, color: str, kind: str, k: int) -> None:
    x, y = view.xy(point)[0]
    view.ax.plot([x], [y], color=color, gid=f"{kind}-{k}", **_MARKERS[kind])


def _draw_paths(view: View, data: Union[TrajectoryData, "MpcData"], colors: List[str],
                upto: Optional[int] = None) -> None:
    """Each agent's path (up to sample `upto`), labelled by name, gid path-k."""
    for k, path in enumerate(data.positions):
        xy = view.xy(path if upto is None else path[: upto + 1])
        line, = view.ax.plot(xy[:, 0], xy[:, 1], "-", color=colors[k], lw=1.5, label=data.names[k])
        line.set_gid(f"path-{k}")


def _draw_markers(view: View, data: Union[TrajectoryData, "MpcData"], colors: List[str]) -> None:
    """Starts, goals (when known, with a dotted line from the final position) and final positions."""
    for k, path in enumerate(data.positions):
        _mark(view, path[0], colors[k], "start", k)
        if data.goals_known:
            ends = view.xy(np.vstack([path[-1], data.goals[k]]))
            view.ax.plot(ends[:, 0], ends[:, 1], ":", color=colors[k], lw=1)
            _mark(view, data.goals[k], colors[k], "goal", k)
        _mark(view, path[-1], colors[k], "final", k)


def _draw_discs(view: View, data: Union[TrajectoryData, "MpcData"], colors: List[str], t: int,
                alpha: float = 0.25) -> None:
    """Every agent's disc of its own radius at sample t (a sphere's outline in a projection)."""
    for k, path in enumerate(data.positions):
        centre = tuple(view.xy(path[t])[0])
        view.ax.add_patch(Circle(centre, data.radii[k], color=colors[k], alpha=alpha, gid=f"disc-{k}"))


_OBSTACLE_STYLE = dict(facecolor="0.78", edgecolor="0.45", lw=0.8, zorder=0.5)  # under paths and discs


def _hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of 2-D points (k × 2), counter-clockwise (Andrew's monotone chain)."""
    ordered = sorted({(float(x), float(y)) for x, y in points})

    def chain(sequence):
        out: List[Tuple[float, float]] = []
        for p in sequence:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(ordered if len(ordered) < 3 else chain(ordered) + chain(reversed(ordered)))


def _obstacle_patch(view: View, obstacle: ObstacleOutline) -> Any:
    """A sphere's circle (its projection too), a box's rectangle, a polytope's projected hull."""
    if obstacle.shape == "sphere":
        return Circle(tuple(view.xy(obstacle.center)[0]), obstacle.radius, **_OBSTACLE_STYLE)
    corners = view.xy(obstacle.vertices)
    if obstacle.shape == "box":
        low, high = corners.min(axis=0), corners.max(axis=0)
        return Rectangle(tuple(low), *(high - low), **_OBSTACLE_STYLE)
    return Polygon(_hull(corners), closed=True, **_OBSTACLE_STYLE)


def _draw_obstacles(view: View, data: Union[TrajectoryData, "MpcData"]) -> None:
    """Every obstacle filled grey (gid obstacle-k), its name at its centre (gid obstacle-label-k)."""
    for k, obstacle in enumerate(data.obstacles):
        patch = _obstacle_patch(view, obstacle)
        patch.set_gid(f"obstacle-{k}")
        view.ax.add_patch(patch)
        if obstacle.name:
            extent = view.xy(obstacle.extent())
            centre = (extent.min(axis=0) + extent.max(axis=0)) / 2
            label = view.ax.text(*centre, obstacle.name, ha="center", va="center", fontsize=7, color="0.25",
                                 zorder=0.6, gid=f"obstacle-label-{k}")
            label.set_in_layout(False)


def _draw_pair(view: View, data: Union[TrajectoryData, "MpcData"], closest: Closest) -> None:
    """The closest pair linked at its sample; its numbers are in the legend, not over the paths."""
    i, j, t, _ = closest
    ends = view.xy(np.vstack([data.positions[i][t], data.positions[j][t]]))
    view.ax.plot(ends[:, 0], ends[:, 1], gid="closest-pair", **_PAIR_LINE)


def _pair_text(data: Union[TrajectoryData, "MpcData"], closest: Closest) -> str:
    """The closest pair's distance, required distance r_i + r_j and clearance, three short lines."""
    i, j, t, distance = closest
    required = data.radii[i] + data.radii[j]
    return (f"closest: agents {i}-{j}, t = {t}\n{distance:.3f} m, needs {required:.3f} m\n"
            f"clearance {distance - required:+.3f} m")


def _label_starts(view: View, data: Union[TrajectoryData, "MpcData"], colors: List[str]) -> None:
    """The agent's index next to each start, offset away from the starts' centroid (outward,
    where paths are sparse). Left out of the layout: removing one moves nothing."""
    starts = np.vstack([view.xy(p[0]) for p in data.positions])
    centre = starts.mean(axis=0)
    for k, start in enumerate(starts):
        away = start - centre
        norm = np.linalg.norm(away)
        u = away / norm if norm > 1e-9 * (1 + np.abs(starts).max()) else np.array([0.0, 1.0])
        text = view.ax.annotate(str(k), tuple(start), xytext=tuple(12 * u), textcoords="offset points",
                                ha=_side(u[0], "left", "right"), va=_side(u[1], "bottom", "top"),
                                fontsize=7, fontweight="bold", color=colors[k], gid=f"start-label-{k}")
        text.set_in_layout(False)


def _side(component: float, positive: str, negative: str) -> str:
    return positive if component > 0.3 else negative if component < -0.3 else "center"


def start_labels(ax: Any) -> List[Any]:
    """The start labels drawn in ax, in agent order."""
    return [t for t in ax.texts if (t.get_gid() or "").startswith("start-label-")]


def _drop_colliding_labels(fig: Figure) -> None:
    """Draws the figure (its final layout) and removes each start label whose box meets an
    earlier one's, in agent order: deterministic, and labels never overlap. Boxes scale with
    the dpi, so what holds here holds in the saved file."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        kept: List[Bbox] = []
        for label in start_labels(ax):
            box = label.get_window_extent(renderer).padded(1.0)
            if any(box.overlaps(other) for other in kept):
                label.remove()
            else:
                kept.append(box)


def _add_legends(fig: Figure, data: Union[TrajectoryData, "MpcData"], colors: List[str],
                 kinds: Sequence[str], closest: Optional[Closest], title: Optional[str] = None) -> None:
    """Right of the axes: the markers (and the closest pair's numbers) at the top; the agents'
    names below, up to LEGEND_MAX_AGENTS (more agents: index labels at the starts)."""
    handles = [Line2D([], [], color="dimgray", label=_MARKER_LABELS[kind], **_MARKERS[kind]) for kind in kinds]
    if data.obstacles:
        handles.append(Patch(label="obstacle", **{k: v for k, v in _OBSTACLE_STYLE.items() if k != "zorder"}))
    if closest is not None:
        handles.append(Line2D([], [], label=_pair_text(data, closest), **_PAIR_LINE))
    markers = fig.legend(handles=handles, loc="outside right upper", fontsize=8, title=title, title_fontsize=8)
    markers.set_gid("marker-legend")
    if len(data.positions) <= LEGEND_MAX_AGENTS:
        names = [Line2D([], [], color=c, lw=2.5, label=name) for c, name in zip(colors, data.names)]
        agents = fig.legend(handles=names, loc="outside right lower", fontsize=8, title="agents", title_fontsize=8)
        agents.set_gid("agent-legend")


def _legend(fig: Figure, gid: str) -> Optional[Any]:
    return next((legend for legend in fig.legends if legend.get_gid() == gid), None)


def _headline(count: int, what: str, dim: int, closest: Optional[Closest]) -> str:
    """The figure's title: short lines, the projections named for 3-D."""
    lines = [f"{count} agents, {what}"]
    if closest is not None:
        lines[0] += f"; discs at t = {closest[2]} (closest approach)"
    if dim > 2:
        lines.append(f"3-D: drawn as {_plane_names(_planes(dim))} projections")
    return "\n".join(lines)


def _trajectory_layers(views: List[View], data: Union[TrajectoryData, "MpcData"], colors: List[str],
                       closest: Optional[Closest]) -> None:
    """The layers of a static trajectory figure, bottom to top, in every view."""
    for view in views:
        _draw_obstacles(view, data)
        if closest is not None:
            _draw_discs(view, data, colors, closest[2])
        _draw_paths(view, data, colors)
        _draw_markers(view, data, colors)
        if closest is not None:
            _draw_pair(view, data, closest)
        _style_view(view, data, three_d=len(views) > 1)
        if len(data.positions) > LEGEND_MAX_AGENTS:
            _label_starts(view, data, colors)


def _static_figure(data: Union[TrajectoryData, "MpcData"], closest: Optional[Closest], what: str,
                   kinds: Sequence[str], legend_title: Optional[str], path: Optional[PathLike]) -> Figure:
    fig, views = _view_figure(data.dim)
    colors = _colors_of(data)
    _trajectory_layers(views, data, colors, closest)
    _add_legends(fig, data, colors, kinds, closest, legend_title)
    fig.suptitle(_headline(len(data.positions), what, data.dim, closest), fontsize=10)
    if len(data.positions) > LEGEND_MAX_AGENTS:
        _drop_colliding_labels(fig)
    return _finish(fig, path)


def draw_trajectories(ax: Any, data: TrajectoryData) -> None:
    """Paths, starts (filled circles), goals (hollow squares), final positions (stars) and every
    agent's disc of its own radius at the step of closest approach, that pair linked by a dashed
    line. ax: one Axes, or two (x-y, x-z) for 3-D positions."""
    _trajectory_layers(_as_views(ax, data.dim), data, _colors_of(data), data.closest)


def trajectory_figure(data: TrajectoryData, path: Optional[PathLike] = None) -> Figure:
    """The trajectory figure of `data` (see draw_trajectories) with its legends."""
    return _static_figure(data, data.closest, f"solver {data.solver}", ("start", "goal", "final"), None, path)


def trajectories(result: Any, path: Optional[PathLike] = None) -> Figure:
    """The trajectory figure of a turboadmm.Result."""
    return trajectory_figure(data_from_result(result), path)


def trajectories_from_files(scenario_path: PathLike, result_path: PathLike, path: Optional[PathLike] = None) -> Figure:
    """The trajectory figure from a scenario file and a `turboadmm solve --json` file."""
    import json

    with open(scenario_path) as s, open(result_path) as r:
        return trajectory_figure(data_from_json(json.load(s), json.load(r)), path)


def _draw_frame_layers(views: List[View], data: Union[TrajectoryData, "MpcData"], colors: List[str],
                       t: int) -> Optional[Closest]:
    """Sample t in every view: paths so far, goals, discs and positions now, the closest pair."""
    closest = _closest_at(data, t)
    for view in views:
        view.ax.clear()
        _draw_obstacles(view, data)
        _draw_discs(view, data, colors, t, alpha=0.35)
        _draw_paths(view, data, colors, upto=t)
        for k, path in enumerate(data.positions):
            if data.goals_known:
                _mark(view, data.goals[k], colors[k], "goal", k)
            _mark(view, path[t], colors[k], "now", k)
        if closest is not None:
            _draw_pair(view, data, closest)
        _style_view(view, data, three_d=len(views) > 1)
    return closest


def _frame_title(data: Union[TrajectoryData, "MpcData"], closest: Optional[Closest]) -> str:
    if closest is None:
        return "no pairs"
    i, j, _, distance = closest
    return f"closest {i}-{j}: {distance:.3f} m, needs {data.radii[i] + data.radii[j]:.3f} m"


def _draw_frame(fig: Figure, views: List[View], data: TrajectoryData, colors: List[str], t: int) -> None:
    closest = _draw_frame_layers(views, data, colors, t)
    fig.suptitle(f"t = {t}: {_frame_title(data, closest)}", fontsize=10)


def animate(result: Any, path: PathLike, fps: int = 5, dpi: int = 80) -> None:
    """A GIF of the solution, one frame per step (PillowWriter)."""
    _write_gif(data_from_result(result), _draw_frame, ("goal", "now"), path, fps, dpi)


def _write_gif(data: Any, draw_frame: Any, kinds: Sequence[str], path: PathLike, fps: int, dpi: int) -> Figure:
    """One frame per sample of `data`, each drawn by draw_frame(fig, views, data, colors, t),
    as a GIF. The legends are the figure's: drawn once, they outlive the axes' clearing."""
    fig, views = _view_figure(data.dim, height=6.0)
    colors = _colors_of(data)
    _add_legends(fig, data, colors, [k for k in kinds if k != "goal" or data.goals_known], None)
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, os.fspath(path), dpi):
        for t in range(len(data.positions[0])):
            draw_frame(fig, views, data, colors, t)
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


@dataclass
class MpcData:
    """What the MPC figures need, from a turboadmm.MpcResult or a `turboadmm mpc --json` dict.
    The geometry (positions, goals, names, radii) is empty when it cannot be had: an
    MpcResult without its Problem, a JSON file without executed trajectories."""

    positions: List[np.ndarray]  # per agent, (steps+1) × d: the plant's positions, every coordinate
    goals: List[np.ndarray]  # per agent, d; the last executed position when goals_known is False
    goals_known: bool
    names: List[str]
    d_safe: float
    radii: List[float]  # per agent: the Problem's, the scenario's, else d_safe / 2
    pairs: Optional[List[Tuple[int, int]]]  # None: every pair (a JSON file without a scenario)
    status: List[str]  # per step, lower case as in JSON
    fallback: np.ndarray  # per step, bool
    step_time_s: np.ndarray
    admm_iterations: np.ndarray
    outer_iterations: np.ndarray
    separation: np.ndarray  # per step k, the plant's min separation at sample k+1 (nan: no pairs)
    min_separation: float  # the summary's, over every sample including sample 0 (nan: no pairs)
    obstacles: List[ObstacleOutline] = field(default_factory=list)

    @property
    def steps(self) -> int:
        return len(self.status)

    @property
    def dim(self) -> int:
        """Position coordinates drawn: 2, or 3 (two projections)."""
        return self.positions[0].shape[1] if self.positions else 2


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
    positions, goals, radii, names = [], [], [], []
    if problem is not None and len(result.executed):
        positions, goals, radii, names = _result_agents(problem, result.executed.states)
    d_safe = problem.d_safe if problem is not None else float("nan")
    pairs = [tuple(p) for p in problem.pairs] if problem is not None else None
    obstacles = [outline_of(o) for o in problem.obstacles] if problem is not None else []
    return MpcData(positions, goals, True, names, d_safe, radii, pairs,
                   min_separation=_number(result.summary.min_separation), obstacles=obstacles,
                   **_step_fields(result.steps, getattr))


def _mpc_from_json(result: dict, scenario: Optional[dict]) -> MpcData:
    """Without a scenario the positions are the first two state entries (as for the built-in
    families), the goals unknown (the last executed positions stand in for them) and every
    radius d_safe / 2."""
    agents = result.get("executed") or []
    d_safe = float(result["d_safe"])
    described = _scenario_agents(scenario) if scenario else [{}] * len(agents)
    if agents and len(described) != len(agents):
        raise ValueError(f"the scenario has {len(described)} agents, the MPC JSON {len(agents)}")
    positions, goals = [], []
    for agent, about in zip(agents, described):
        states = np.asarray(agent["states"], dtype=float)  # one row per sample
        C = np.asarray(about["C"], dtype=float) if about.get("C") is not None else np.eye(2, states.shape[1])
        positions.append(_points(states @ C.T))
        reference = about.get("reference")
        goals.append(positions[-1][-1] if reference is None
                     else _points((C @ np.asarray(reference, dtype=float)[-1]).reshape(1, -1))[0])
    known = bool(scenario) and all(about.get("reference") is not None for about in described)
    names = [a.get("name") or f"agent {k}" for k, a in enumerate(agents)]
    radii = [_scenario_radius(about, d_safe) for about in described]
    return MpcData(positions, goals, known, names, d_safe, radii, _scenario_pairs(scenario),
                   min_separation=_number(result.get("summary", {}).get("min_separation")),
                   obstacles=[outline_from_json(o) for o in result.get("obstacles", [])],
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


def _closest_pair(data: MpcData) -> Optional[Closest]:
    """(i, j, sample, distance) of the plant's closest approach: the records give the sample and
    the distance, not the pair, which is the closest one at that sample."""
    sample = _closest_sample(data)
    pair = _closest_at(data, sample[0]) if sample is not None and data.positions else None
    return None if pair is None else (pair[0], pair[1], sample[0], sample[1])


def _mpc_marker_kinds(data: MpcData, *kinds: str) -> List[str]:
    return [k for k in kinds if k != "goal" or data.goals_known]


def _goal_note(data: MpcData) -> Optional[str]:
    return None if data.goals_known else "no goals in the JSON"


def draw_mpc_trajectories(ax: Any, data: MpcData) -> None:
    """Executed paths (labelled by agent, gid path-k), starts (filled circles), goals (hollow
    squares, when known), final positions (stars) and every agent's disc of its own radius at
    the sample of closest approach, that pair linked. ax: one Axes, or two (x-y, x-z) for 3-D."""
    _trajectory_layers(_as_views(ax, data.dim), data, _colors_of(data), _closest_pair(data))


def mpc_trajectories(result: Any, problem: Any = None, path: Optional[PathLike] = None) -> Figure:
    """The executed closed-loop paths of every agent (see draw_mpc_trajectories) with legends."""
    data = _mpc_geometry(result, problem)
    return _static_figure(data, _closest_pair(data), f"closed loop, {data.steps} steps",
                          _mpc_marker_kinds(data, "start", "goal", "final"), _goal_note(data), path)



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



def _draw_mpc_frame(fig: Figure, views: List[View], data: MpcData, colors: List[str], t: int) -> None:
    closest = _draw_frame_layers(views, data, colors, t)
    fig.suptitle(f"{_step_label(data, t)} (of {data.steps} steps)\n{_frame_title(data, closest)}", fontsize=10)


def mpc_animation(result: Any, problem: Any, path: PathLike, fps: int = 5, dpi: int = 80) -> Figure:
    """A GIF (PillowWriter) of the executed closed loop, one frame per sample: steps + 1."""
    return _write_gif(_mpc_geometry(result, problem), _draw_mpc_frame, ("goal", "now"), path, fps, dpi)
