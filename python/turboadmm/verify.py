"""Checks of a returned trajectory in numpy, independent of every solver and of the C++ checks.

Used by the sweep (scripts/sweep.py): a "solved" status is a promise, and this is how it is
verified from the problem data alone — x0, the dynamics (one-step residual and a rollout of
the inputs), the boxes, the pairwise separation at every step, and the objective.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, Optional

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

    def summary(self) -> str:
        return "ok" if self.ok else "; ".join(self.failures)

    def numbers(self) -> Dict[str, float]:
        return {k: getattr(self, k) for k in ("objective", "min_separation", "min_clearance", "dynamics_residual",
                                              "rollout_deviation", "box_excess", "x0_error")}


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


def pair_distance(problem: Problem, i: int, j: int) -> float:
    """r_i + r_j from the agents' radii, d_safe / 2 for an agent without one (computed here, not by the C++)."""
    radius = [problem.agents[k].radius for k in (i, j)]
    return sum(problem.d_safe / 2 if r is None else r for r in radius)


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
    f = _objective(problem, states, inputs)
    if reported_objective is not None and not abs(reported_objective - f) <= OBJECTIVE_TOLERANCE * max(1.0, abs(f)):
        failures.append(f"objective: reported {reported_objective:.10g}, recomputed {f:.10g}")
    return Verification(not failures, failures, f, separation, residual, deviation, box, x0_error, clearance)


__all__ = ["Verification", "verify", "pair_distance", "COLLISION_TOLERANCE", "BOUND_TOLERANCE", "DYNAMICS_TOLERANCE"]
