"""The stationarity gap (BENCHMARKS.md): how much a local NLP solver improves a trajectory.

IPOPT (from the casadi wheel) solves the exact nonconvex problem of docs/design.md §1 —
the same objective with the ½ convention, the dynamics as equalities from the fixed x0, the
boxes (infinite sides dropped) and ‖C_i x_i,t − C_j x_j,t‖² ≥ d_ij² (d_ij = r_i + r_j, d_safe
without radii) for every listed pair
and t = 1..T — started from the given trajectory. The gap is the relative objective decrease
(f_ours − f_ipopt) / |f_ours|: about 0 at a local minimum, positive when a nearby better
point exists. Solvers land in different local minima, so IPOPT is started close to ours
(small barrier parameter and bound push) to find the minimum of our basin, not another one.
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from ._core import Problem, Trajectory, objective
from .verify import pair_distance

# IPOPT's own words for a converged run.
IPOPT_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

DEFAULT_IPOPT_OPTIONS: Dict[str, object] = {
    "tol": 1e-8,
    "constr_viol_tol": 1e-8,
    "acceptable_iter": 0,  # never stop at the looser "acceptable" level
    "max_iter": 3000,
    # Start where we are: a small barrier parameter and bound push keep the first iterates
    # near the given trajectory (the default mu_init = 0.1 recentres it first).
    "mu_init": 1e-5,
    "bound_push": 1e-8,
    "bound_frac": 1e-8,
    "print_level": 0,
    "sb": "yes",  # no banner
}


@dataclasses.dataclass
class StationarityGap:
    """IPOPT's answer from our trajectory; `gap` is nan when IPOPT did not converge."""

    gap: float
    status: str
    success: bool
    objective: float          # ours, turboadmm.objective
    ipopt_objective: float
    ipopt_min_separation: float   # the least-clearance pair's distance
    ipopt_min_clearance: float    # … minus its pair distance (≥ −1e-6: collision-free)
    ipopt_iterations: int
    time_s: float
    trajectory: Trajectory    # IPOPT's point


class _Nlp:
    """The exact problem as a casadi NLP over z = [agent 0: vec(X) (n × T), vec(U) (m × T); agent 1: …]."""

    def __init__(self, problem: Problem):
        import casadi as ca  # imported here: the rest of the package does not need casadi

        self.problem = problem
        T = problem.horizon
        self.blocks: List[tuple] = []  # per agent: (offset, n, m)
        states, inputs, f, lower, upper, dynamics = [], [], 0, [], [], []
        offset = 0
        for a in problem.agents:
            n, m = a.state_dim, a.input_dim
            X = ca.SX.sym("x", n, T)
            U = ca.SX.sym("u", m, T)
            self.blocks.append((offset, n, m))
            offset += (n + m) * T
            states.append(X)
            inputs.append(U)
            f += self._agent_objective(ca, a, X, U, T)
            dynamics.append(self._dynamics(ca, a, X, U, T))
            lower += [np.repeat(a.x_min[:, None], T, axis=1).ravel(order="F"),
                      np.repeat(a.u_min[:, None], T, axis=1).ravel(order="F")]
            upper += [np.repeat(a.x_max[:, None], T, axis=1).ravel(order="F"),
                      np.repeat(a.u_max[:, None], T, axis=1).ravel(order="F")]
        collisions = [self._squared_distances(ca, problem, states, i, j) for i, j in problem.pairs]
        self.z = ca.vertcat(*[ca.vertcat(ca.vec(X), ca.vec(U)) for X, U in zip(states, inputs)])
        self.f = f
        self.num_dynamics = sum(int(d.numel()) for d in dynamics)
        self.g = ca.vertcat(*dynamics, *collisions)
        self.z_lower = np.concatenate(lower)
        self.z_upper = np.concatenate(upper)
        num_collisions = int(self.g.numel()) - self.num_dynamics
        squared = [np.full(T, pair_distance(problem, i, j) ** 2) for i, j in problem.pairs]
        self.g_lower = np.concatenate([np.zeros(self.num_dynamics), *squared])
        self.g_upper = np.concatenate([np.zeros(self.num_dynamics), np.full(num_collisions, np.inf)])
        self.objective_function = ca.Function("f", [self.z], [self.f])

    @staticmethod
    def _agent_objective(ca, a, X, U, T):
        r = a.reference
        dx = X[:, : T - 1] - r[:, 1:T]
        dxT = X[:, T - 1] - r[:, T]
        dx0 = a.x0 - r[:, 0]  # x_0 is data: a constant, as in turboadmm.objective
        return (0.5 * float(dx0 @ a.Q @ dx0)
                + 0.5 * ca.sum1(ca.sum2(dx * ca.mtimes(a.Q, dx)))
                + 0.5 * ca.sum1(ca.sum2(U * ca.mtimes(a.R, U)))
                + 0.5 * ca.dot(dxT, ca.mtimes(a.Q_T, dxT)))

    @staticmethod
    def _dynamics(ca, a, X, U, T):
        previous = ca.horzcat(ca.DM(a.x0), X[:, : T - 1])
        return ca.vec(X - ca.mtimes(a.A, previous) - ca.mtimes(a.B, U))

    @staticmethod
    def _squared_distances(ca, problem, states, i, j):
        ai, aj = problem.agents[i], problem.agents[j]
        gap = ca.mtimes(ai.C, states[i]) - ca.mtimes(aj.C, states[j])
        return ca.sum1(gap * gap).T  # t = 1..T

    def pack(self, trajectory: Trajectory) -> np.ndarray:
        parts = []
        for x, u in zip(trajectory.states, trajectory.inputs):
            parts += [np.asarray(x)[:, 1:].ravel(order="F"), np.asarray(u).ravel(order="F")]
        return np.concatenate(parts)

    def unpack(self, z: np.ndarray) -> Trajectory:
        T = self.problem.horizon
        states, inputs = [], []
        for a, (offset, n, m) in zip(self.problem.agents, self.blocks):
            X = z[offset: offset + n * T].reshape((n, T), order="F")
            U = z[offset + n * T: offset + (n + m) * T].reshape((m, T), order="F")
            states.append(np.hstack([a.x0[:, None], X]))
            inputs.append(U.copy())
        return Trajectory(states, inputs)

    def objective_at(self, trajectory: Trajectory) -> float:
        return float(self.objective_function(self.pack(trajectory)))


def nlp_objective(problem: Problem, trajectory: Trajectory) -> float:
    """The NLP's objective at `trajectory` (equal to turboadmm.objective: a consistency check)."""
    return _Nlp(problem).objective_at(trajectory)


def _least_clearance(problem: Problem, trajectory: Trajectory):
    """(distance, clearance) of the pair and step t = 1..T with the least clearance."""
    best = (math.inf, math.inf)
    for i, j in problem.pairs:
        pi = problem.agents[i].C @ np.asarray(trajectory.states[i])[:, 1:]
        pj = problem.agents[j].C @ np.asarray(trajectory.states[j])[:, 1:]
        closest = float(np.min(np.linalg.norm(pi - pj, axis=0)))
        if closest - pair_distance(problem, i, j) < best[1]:
            best = (closest, closest - pair_distance(problem, i, j))
    return best


def solve_nlp(problem: Problem, start: Trajectory, ipopt_options: Optional[Dict[str, object]] = None):
    """IPOPT on the exact problem from `start`: (trajectory, objective, status, iterations, seconds)."""
    import casadi as ca

    began = time.perf_counter()
    nlp = _Nlp(problem)
    options = {**DEFAULT_IPOPT_OPTIONS, **(ipopt_options or {})}
    solver = ca.nlpsol("exact", "ipopt", {"x": nlp.z, "f": nlp.f, "g": nlp.g},
                       {"print_time": False, "error_on_fail": False,
                        **{"ipopt." + k: v for k, v in options.items()}})
    z0 = np.clip(nlp.pack(start), nlp.z_lower, nlp.z_upper)
    out = solver(x0=z0, lbx=nlp.z_lower, ubx=nlp.z_upper, lbg=nlp.g_lower, ubg=nlp.g_upper)
    stats = solver.stats()
    z = np.asarray(out["x"]).ravel()
    return (nlp.unpack(z), float(out["f"]), str(stats.get("return_status", "unknown")),
            int(stats.get("iter_count", -1)), time.perf_counter() - began)


def stationarity_gap(problem: Problem, trajectory: Trajectory,
                     ipopt_options: Optional[Dict[str, object]] = None) -> StationarityGap:
    """IPOPT on the exact nonconvex problem started from `trajectory`; its relative decrease.

    gap = (f_ours − f_ipopt) / |f_ours| with f_ours = turboadmm.objective(problem, trajectory);
    nan when IPOPT did not converge (see `status`). Options override DEFAULT_IPOPT_OPTIONS
    (IPOPT's names, without the "ipopt." prefix).
    """
    ours = objective(problem, trajectory)
    found, f_ipopt, status, iterations, seconds = solve_nlp(problem, trajectory, ipopt_options)
    success = status in IPOPT_SUCCESS
    gap = (ours - f_ipopt) / abs(ours) if success and ours != 0.0 else (0.0 if success else math.nan)
    separation, clearance = _least_clearance(problem, found)
    return StationarityGap(gap=gap, status=status, success=success, objective=ours, ipopt_objective=f_ipopt,
                           ipopt_min_separation=separation, ipopt_min_clearance=clearance, ipopt_iterations=iterations,
                           time_s=seconds, trajectory=found)


__all__: Sequence[str] = ["StationarityGap", "stationarity_gap", "solve_nlp", "nlp_objective",
                          "DEFAULT_IPOPT_OPTIONS", "IPOPT_SUCCESS"]
