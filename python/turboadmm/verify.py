"""Checks of a returned trajectory in numpy, independent of every solver and of the C++ checks.

Used by the sweep (scripts/sweep.py): a "solved" status is a promise, and this is how it is
verified from the problem data alone — x0, the dynamics (one-step residual and a rollout of
the inputs), the boxes, the pairwise separation at every step, every agent's clearance of every
obstacle at every step (distances computed here: spheres and boxes in closed form, polytopes by
an exact projection), and the objective.
"""
from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Dict, List, Optional, Tuple

import numpy as np

from ._core import Problem, Trajectory

# The promise of "solved" (SqpSettings defaults): every pair's separation ≥ its distance
# r_i + r_j − 1e-6 (d_safe without radii), boxes within
# 1e-4·max(1, |bound|), dynamics rows within 1e-4·max(1, |x_t+1|, |A x_t|, |B u_t|).
COLLISION_TOLERANCE = 1e-6
BOUND_TOLERANCE = 1e-4
DYNAMICS_TOLERANCE = 1e-4
X0_TOLERANCE = 1e-9


@dataclasses.dataclass
class Verification:
    ok: bool
    failures: List[str]            # empty when ok; else one short "what: value" per failed check
    objective: float               # recomputed (½ convention, docs/design.md §1)
    min_separation: float          # the distance of the pair and step (t = 0..T) with the least clearance
    dynamics_residual: float       # max one-step residual, relative to the row's terms
    rollout_deviation: float       # max |rollout(x0, inputs) − states|, relative to max(1, |states|)
    box_excess: float              # max excess relative to max(1, |bound|)
    x0_error: float
    min_clearance: float = math.nan  # least distance − pair distance (r_i + r_j; d_safe without radii)
    min_obstacle_clearance: float = math.inf  # least signed obstacle distance − the agent's radius

    def summary(self) -> str:
        return "ok" if self.ok else "; ".join(self.failures)

    def numbers(self) -> Dict[str, float]:
        return {k: getattr(self, k) for k in ("objective", "min_separation", "min_clearance", "min_obstacle_clearance",
                                              "dynamics_residual", "rollout_deviation", "box_excess", "x0_error")}


def _relative_excess(values: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Largest excess over a finite bound, relative to max(1, |bound|); 0 inside (infinite sides never count)."""
    worst = 0.0
    for bound, sign in ((lower, -1.0), (upper, 1.0)):
        finite = np.isfinite(bound)
        if values.size and finite.any():
            excess = sign * (values[finite] - bound[finite][:, None])
            worst = max(worst, float(np.max(excess / np.maximum(1.0, np.abs(bound[finite]))[:, None])))
    return worst


def _objective(problem: Problem, states: List[np.ndarray], inputs: List[np.ndarray]) -> float:
    f = 0.0
    T = problem.horizon
    for a, x, u in zip(problem.agents, states, inputs):
        dx = x - a.reference
        f += 0.5 * float(np.einsum("it,ij,jt->", dx[:, :T], a.Q, dx[:, :T]))
        f += 0.5 * float(np.einsum("it,ij,jt->", u, a.R, u))
        f += 0.5 * float(dx[:, T] @ a.Q_T @ dx[:, T])
    return f


def agent_radius(problem: Problem, i: int) -> float:
    """Agent i's radius, d_safe / 2 without one (computed here, not by the C++)."""
    r = problem.agents[i].radius
    return problem.d_safe / 2 if r is None else r


def pair_distance(problem: Problem, i: int, j: int) -> float:
    """r_i + r_j from the agents' radii, d_safe / 2 for an agent without one (computed here, not by the C++)."""
    return agent_radius(problem, i) + agent_radius(problem, j)


def _least_clearance(problem: Problem, states: List[np.ndarray]):
    """(distance, clearance) of the pair and step with the least clearance."""
    best = (math.inf, math.inf)
    positions = [a.C @ x for a, x in zip(problem.agents, states)]
    for i, j in problem.pairs:
        closest = float(np.min(np.linalg.norm(positions[i] - positions[j], axis=0)))
        clearance = closest - pair_distance(problem, i, j)
        if clearance < best[1]:
            best = (closest, clearance)
    return best


def sphere_distances(center: np.ndarray, radius: float, points: np.ndarray) -> np.ndarray:
    """Signed distance of each column of `points` (d × k) to the ball."""
    return np.linalg.norm(points - np.asarray(center, dtype=float)[:, None], axis=0) - radius


def box_distances(lower: np.ndarray, upper: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Signed distance of each column to the box: outside to its closest point (the clamp),
    inside minus the distance to the nearest face."""
    lower, upper = (np.asarray(v, dtype=float)[:, None] for v in (lower, upper))
    outside = np.linalg.norm(points - np.clip(points, lower, upper), axis=0)
    depth = np.minimum((points - lower).min(axis=0), (upper - points).min(axis=0))
    return np.where(outside > 0, outside, -depth)


def polytope_distances(normals: np.ndarray, offsets: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Signed distance of each column to {x : A x ≤ b}. Inside: minus the distance to the nearest
    face's plane (the largest ball about the point stays inside every half-space). Outside: the
    exact projection q = p − A_Sᵀλ onto the planes of some set S of at most d faces with λ ≥ 0
    and A q ≤ b (the KKT conditions of min ‖x − p‖, sufficient: the problem is convex), found by
    trying every such set; should rounding reject them all, the largest face residual, a lower
    bound of the distance (a check then errs towards failing)."""
    A, b = np.asarray(normals, dtype=float), np.asarray(offsets, dtype=float)
    residual = (A @ points - b[:, None]) / np.linalg.norm(A, axis=1)[:, None]
    worst = residual.max(axis=0)
    tol = 1e-9 * max(1.0, float(np.abs(b).max()), float(np.abs(points).max(initial=0.0)))
    best = np.full(points.shape[1], np.inf)
    for S in _face_sets(len(b), A.shape[1]):
        AS = A[list(S)]
        gram = AS @ AS.T
        if np.linalg.cond(gram) > 1e12:  # dependent faces: no single point on all their planes
            continue
        lam = np.linalg.solve(gram, AS @ points - b[list(S)][:, None])
        q = points - AS.T @ lam
        kkt = (lam >= -tol).all(axis=0) & (A @ q - b[:, None] <= tol).all(axis=0)
        best = np.where(kkt, np.minimum(best, np.linalg.norm(points - q, axis=0)), best)
    outside = np.where(np.isfinite(best), best, worst)
    return np.where(worst > 0, outside, worst)


def _face_sets(faces: int, dim: int):
    return itertools.chain.from_iterable(itertools.combinations(range(faces), k) for k in range(1, dim + 1))


def obstacle_distances(obstacle, points: np.ndarray) -> np.ndarray:
    """Signed distance of each column of `points` (d × k) to a turboadmm.Obstacle, computed here."""
    shape = str(obstacle.shape)
    if shape == "sphere":
        return sphere_distances(obstacle.center, obstacle.radius, points)
    if shape == "box":
        return box_distances(obstacle.lower, obstacle.upper, points)
    return polytope_distances(obstacle.normals, obstacle.offsets, points)


def _least_obstacle_clearance(problem: Problem, states: List[np.ndarray]) -> Tuple[float, Optional[str]]:
    """The least clearance (signed distance − the agent's radius) over agents, obstacles and
    steps t = 0..T, and what it is in words when it is below −COLLISION_TOLERANCE."""
    best, where = math.inf, None
    for k, obstacle in enumerate(problem.obstacles):
        for i, (agent, x) in enumerate(zip(problem.agents, states)):
            clearance = obstacle_distances(obstacle, agent.C @ x) - agent_radius(problem, i)
            t = int(np.argmin(clearance))
            if clearance[t] < best:
                best = float(clearance[t])
                name = f" ('{obstacle.name}')" if obstacle.name else ""
                where = (f"obstacle: agent {i} at step {t} is {best + agent_radius(problem, i):.6g} m from obstacle {k}{name}, "
                         f"{-best:.6g} short of its radius {agent_radius(problem, i):.6g}")
    return best, where if best < -COLLISION_TOLERANCE else None


def _dynamics(problem: Problem, states, inputs):
    """(max relative one-step residual, max relative deviation of the input rollout from the states)."""
    residual = deviation = 0.0
    for a, x, u in zip(problem.agents, states, inputs):
        Ax, Bu = a.A @ x[:, :-1], a.B @ u
        scale = np.maximum.reduce([np.ones_like(Ax), np.abs(x[:, 1:]), np.abs(Ax), np.abs(Bu)])
        residual = max(residual, float(np.max(np.abs(x[:, 1:] - Ax - Bu) / scale)))
        rolled = np.empty_like(x)
        rolled[:, 0] = a.x0
        for t in range(problem.horizon):
            rolled[:, t + 1] = a.A @ rolled[:, t] + a.B @ u[:, t]
        deviation = max(deviation, float(np.max(np.abs(rolled - x)) / max(1.0, float(np.max(np.abs(x))))))
    return residual, deviation


OBJECTIVE_TOLERANCE = 1e-8


def verify(problem: Problem, trajectory: Trajectory, reported_objective: Optional[float] = None) -> Verification:
    """Every check of a feasible trajectory, from the problem's data only; with `reported_objective`
    (a solver's claim), also that it equals the recomputed objective within 1e-8·max(1, |f|)."""
    T = problem.horizon
    states = [np.asarray(x, dtype=float) for x in trajectory.states]
    inputs = [np.asarray(u, dtype=float) for u in trajectory.inputs]
    failures: List[str] = []
    shapes_ok = len(states) == len(inputs) == problem.num_agents and all(
        x.shape == (a.state_dim, T + 1) and u.shape == (a.input_dim, T)
        for a, x, u in zip(problem.agents, states, inputs))
    if not shapes_ok:
        return Verification(False, ["shape: trajectory does not match the problem"], math.nan, math.nan,
                            math.inf, math.inf, math.inf, math.inf)
    if not all(np.all(np.isfinite(x)) for x in states + inputs):
        return Verification(False, ["finite: trajectory has nan or inf"], math.nan, math.nan,
                            math.inf, math.inf, math.inf, math.inf)
    x0_error = max(float(np.max(np.abs(x[:, 0] - a.x0))) for a, x in zip(problem.agents, states))
    residual, deviation = _dynamics(problem, states, inputs)
    box = max(max(_relative_excess(x[:, 1:], a.x_min, a.x_max), _relative_excess(u, a.u_min, a.u_max))
              for a, x, u in zip(problem.agents, states, inputs))
    separation, clearance = _least_clearance(problem, states)
    if x0_error > X0_TOLERANCE:
        failures.append(f"x0: off by {x0_error:.3g}")
    if residual > DYNAMICS_TOLERANCE:
        failures.append(f"dynamics: residual {residual:.3g}")
    if box > BOUND_TOLERANCE:
        failures.append(f"boxes: excess {box:.3g}")
    if clearance < -COLLISION_TOLERANCE:
        failures.append(f"separation: {separation:.6g}, {-clearance:.6g} short of the pair's distance")
    obstacle_clearance, inside = _least_obstacle_clearance(problem, states)
    if inside:
        failures.append(inside)
    f = _objective(problem, states, inputs)
    if reported_objective is not None and not abs(reported_objective - f) <= OBJECTIVE_TOLERANCE * max(1.0, abs(f)):
        failures.append(f"objective: reported {reported_objective:.10g}, recomputed {f:.10g}")
    return Verification(not failures, failures, f, separation, residual, deviation, box, x0_error, clearance,
                        obstacle_clearance)


__all__ = ["Verification", "verify", "pair_distance", "agent_radius", "obstacle_distances", "sphere_distances", "box_distances",
           "polytope_distances", "COLLISION_TOLERANCE", "BOUND_TOLERANCE", "DYNAMICS_TOLERANCE"]
