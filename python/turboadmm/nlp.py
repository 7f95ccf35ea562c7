"""The stationarity gap (BENCHMARKS.md): how much a local NLP solver improves a trajectory.

IPOPT (from the casadi wheel) solves the exact nonconvex problem of docs/design.md §1 —
the same objective with the ½ convention, the dynamics as equalities from the fixed x0, the
boxes (infinite sides dropped), ‖C_i x_i,t − C_j x_j,t‖² ≥ d_ij² (d_ij = r_i + r_j, d_safe
without radii) for every listed pair and ‖C_i x_i,t − c‖² ≥ (R + r_i)² for every agent and
sphere obstacle (centre c, radius R), t = 1..T — started from the given trajectory. Box and
polytope obstacles are refused (NotImplementedError): their outsides have no such smooth row. The gap is the relative objective decrease
(f_ours − f_ipopt) / |f_ours|: about 0 at a local minimum, positive when a nearby better
point exists. Solvers land in different local minima, so IPOPT is started close to ours
(small barrier parameter and bound push) to find the minimum of our basin, not another one.
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ._core import Problem, Trajectory, objective
from .verify import agent_radius, pair_distance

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


def sphere_obstacle_rows(problem: Problem) -> List[Tuple[int, np.ndarray, float]]:
    """(agent i, centre c, (R + r_i)²) for every agent and obstacle: the rows
    ‖C_i x_i,t − c‖² ≥ (R + r_i)², t = 1..T. The NLP baselines keep sphere obstacles only: a box
    or polytope raises NotImplementedError naming it."""
    rows = []
    for k, o in enumerate(problem.obstacles):
        if str(o.shape) != "sphere":
            name = f" ('{o.name}')" if o.name else ""
            raise NotImplementedError(f"the NLP baselines keep sphere obstacles only: obstacle {k}{name} is a {o.shape}")
        rows += [(i, np.asarray(o.center, dtype=float), (o.radius + agent_radius(problem, i)) ** 2)
                 for i in range(problem.num_agents)]
    return rows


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
        spheres = sphere_obstacle_rows(problem)
        collisions += [self._squared_distances_to(ca, problem.agents[i], states[i], c) for i, c, _ in spheres]
        self.z = ca.vertcat(*[ca.vertcat(ca.vec(X), ca.vec(U)) for X, U in zip(states, inputs)])
        self.f = f
        self.num_dynamics = sum(int(d.numel()) for d in dynamics)
        self.g = ca.vertcat(*dynamics, *collisions)
        self.z_lower = np.concatenate(lower)
        self.z_upper = np.concatenate(upper)
        num_collisions = int(self.g.numel()) - self.num_dynamics
        squared = [np.full(T, pair_distance(problem, i, j) ** 2) for i, j in problem.pairs]
        squared += [np.full(T, least) for _, _, least in spheres]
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

    @staticmethod
    def _squared_distances_to(ca, agent, X, center):
        gap = ca.mtimes(agent.C, X) - ca.repmat(ca.DM(center), 1, X.shape[1])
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


# ---------------------------------------------------------------------------------------------
# Baselines: IPOPT and FATROP (casadi) on the exact nonconvex problem, solved from scratch —
# the NLP solvers a user would pick instead of ours (docs/nlp_baselines.md).
# ---------------------------------------------------------------------------------------------

# The feasibility the sweep promises (verify.COLLISION_TOLERANCE = 1e-6 on the distance): a
# squared-distance row violated by 1e-8 is ~2.5e-9 m short at d = 2 m, well inside it.
# tol (the scaled KKT error) 1e-6 for both: FATROP at 1e-8 stops on crossing-2 at iteration 17
# with return code 1 (inf_du ~2e-7, its line search stalls at the noise level), a failure
# that says nothing about the solution; feasibility stays at 1e-8 for both.
BASELINE_IPOPT_OPTIONS: Dict[str, object] = {
    "tol": 1e-6,
    "constr_viol_tol": 1e-8,
    "acceptable_iter": 0,        # never stop at the looser "acceptable" level
    "max_iter": 3000,
    "max_wall_time": 120.0,      # a run over the cap is a failure (Maximum_WallTime_Exceeded)
    "linear_solver": "mumps",    # casadi's IPOPT: MUMPS, sequential (OMP_NUM_THREADS=1 for its BLAS)
    "print_level": 0,
    "sb": "yes",
}
BASELINE_FATROP_OPTIONS: Dict[str, object] = {
    "tol": 1e-6,
    "constr_viol_tol": 1e-8,
    "acceptable_iter": 0,
    "max_iter": 3000,
    "print_level": 0,
}
# FATROP has no wall-time option through casadi; the cap is enforced by the caller (the
# benchmark runs each FATROP solve in a worker process killed at the cap) and checked here.
BASELINE_WALL_S = 120.0


@dataclasses.dataclass
class BaselineResult:
    """One IPOPT / FATROP run on the exact problem; `verified` = converged and passes turboadmm.verify."""

    solver: str
    start: str
    status: str               # the solver's own word (return_status)
    success: bool             # the solver says it converged (within the wall-time cap)
    verified: bool            # success and verify.verify(problem, trajectory).ok (r_i + r_j, dynamics, boxes)
    failures: List[str]       # verify's failures (empty when it passes)
    objective: float          # turboadmm.objective at the returned trajectory
    solver_objective: float   # the solver's f (the same objective, a consistency check)
    iterations: int
    build_s: float            # casadi graph (SX) construction + nlpsol creation
    graph_s: float            # … of which the SX graph
    solve_s: float            # the solver call alone
    min_separation: float
    min_clearance: float      # least distance − pair distance (≥ −1e-6: collision-free)
    trajectory: Trajectory


def cheap_guess(problem: Problem) -> Trajectory:
    """The collision-free first guess a user has without any solver: every agent at rest at its start.

    x_t = x0 and u_t = 0 for all t — a trajectory of the dynamics when A x0 = x0 (at rest: zero
    velocity in the double integrators of every built-in family), collision-free when the starts
    are (the generators guarantee it: the scenarios' feasibility witness). Computed in numpy from
    the problem data; check it with verify.verify (the benchmark does, and records a failing guess).
    """
    T = problem.horizon
    states = [np.repeat(np.asarray(a.x0, dtype=float)[:, None], T + 1, axis=1) for a in problem.agents]
    inputs = [np.zeros((a.input_dim, T)) for a in problem.agents]
    return Trajectory(states, inputs)


class _StageNlp:
    """The exact problem stage-wise (FATROP's structure; IPOPT gets the same NLP).

    z = [x_0 (all agents), u_0 (all), x_1, u_1, …, x_{T-1}, u_{T-1}, x_T]; rows per stage k:
    the dynamics x_{k+1} − A x_k − B u_k = 0 (all agents), then the initial-state equality (k = 0)
    or stage k's collision rows ‖C_i x_i,k − C_j x_j,k‖² ≥ d_ij² and sphere obstacle rows
    ‖C_i x_i,k − c‖² ≥ (R + r_i)² (k ≥ 1); finally stage T's. (Path rows first is rejected by FATROP's structure detection: it read the
    x_0 rows as a stage of their own.)
    Boxes on x_1..x_T and u_0..u_{T-1} are variable bounds (x_0 is fixed by its equality rows).
    """

    def __init__(self, problem: Problem, order: str = "dynamics_first"):
        import casadi as ca

        began = time.perf_counter()
        self.problem = problem
        T = problem.horizon
        agents = list(problem.agents)
        self.nx = [a.state_dim for a in agents]
        self.nu = [a.input_dim for a in agents]
        X = [[ca.SX.sym(f"x{k}_{i}", n) for i, n in enumerate(self.nx)] for k in range(T + 1)]
        U = [[ca.SX.sym(f"u{k}_{i}", m) for i, m in enumerate(self.nu)] for k in range(T)]
        blocks, lower, upper = [], [], []
        for k in range(T + 1):
            for i, a in enumerate(agents):
                blocks.append(X[k][i])
                lo, hi = (a.x0, a.x0) if k == 0 else (a.x_min, a.x_max)
                lower.append(np.asarray(lo, float)); upper.append(np.asarray(hi, float))
            if k == T:
                break
            for i, a in enumerate(agents):
                blocks.append(U[k][i])
                lower.append(np.asarray(a.u_min, float)); upper.append(np.asarray(a.u_max, float))
        # x_0: its bounds stay infinite (interior-point solvers dislike lbx = ubx); the equality rows fix it.
        for i, a in enumerate(agents):
            lower[i] = np.full(a.state_dim, -np.inf); upper[i] = np.full(a.state_dim, np.inf)
        self.z = ca.vertcat(*blocks)
        self.z_lower = np.concatenate(lower)
        self.z_upper = np.concatenate(upper)
        squared = {(i, j): pair_distance(problem, i, j) ** 2 for i, j in problem.pairs}
        spheres = sphere_obstacle_rows(problem)
        rows, g_lower, g_upper, equality = [], [], [], []

        def add(expression, lo, hi, eq):
            rows.append(expression)
            size = int(expression.numel())
            g_lower.append(np.broadcast_to(np.asarray(lo, float), (size,)))
            g_upper.append(np.broadcast_to(np.asarray(hi, float), (size,)))
            equality.extend([eq] * size)

        def path(k):
            if k == 0:
                for i, a in enumerate(agents):
                    add(X[0][i] - ca.DM(a.x0), 0.0, 0.0, True)
                return
            for i, j in problem.pairs:
                gap = ca.mtimes(agents[i].C, X[k][i]) - ca.mtimes(agents[j].C, X[k][j])
                add(ca.dot(gap, gap), squared[(i, j)], np.inf, False)
            for i, center, least in spheres:
                gap = ca.mtimes(agents[i].C, X[k][i]) - ca.DM(center)
                add(ca.dot(gap, gap), least, np.inf, False)

        def dynamics(k):
            for i, a in enumerate(agents):
                add(X[k + 1][i] - ca.mtimes(ca.DM(a.A), X[k][i]) - ca.mtimes(ca.DM(a.B), U[k][i]), 0.0, 0.0, True)

        for k in range(T):
            if order == "path_first":
                path(k); dynamics(k)
            else:
                dynamics(k); path(k)
        path(T)
        self.g = ca.vertcat(*rows)
        self.g_lower = np.concatenate(g_lower)
        self.g_upper = np.concatenate(g_upper)
        self.equality = equality
        f = 0.0
        for i, a in enumerate(agents):
            r = np.asarray(a.reference, float)
            dx0 = np.asarray(a.x0, float) - r[:, 0]
            f += 0.5 * float(dx0 @ a.Q @ dx0)  # x_0 is data: a constant, as in turboadmm.objective
            for k in range(1, T + 1):
                W = a.Q if k < T else a.Q_T
                d = X[k][i] - ca.DM(r[:, k])
                f += 0.5 * ca.dot(d, ca.mtimes(ca.DM(W), d))
            for k in range(T):
                f += 0.5 * ca.dot(U[k][i], ca.mtimes(ca.DM(a.R), U[k][i]))
        self.f = f
        self.graph_s = time.perf_counter() - began

    def pack(self, trajectory: Trajectory) -> np.ndarray:
        T = self.problem.horizon
        xs = [np.asarray(x, float) for x in trajectory.states]
        us = [np.asarray(u, float) for u in trajectory.inputs]
        parts = []
        for k in range(T + 1):
            parts += [x[:, k] for x in xs]
            if k < T:
                parts += [u[:, k] for u in us]
        return np.concatenate(parts)

    def unpack(self, z: np.ndarray) -> Trajectory:
        T = self.problem.horizon
        states = [np.empty((n, T + 1)) for n in self.nx]
        inputs = [np.empty((m, T)) for m in self.nu]
        offset = 0
        for k in range(T + 1):
            for i, n in enumerate(self.nx):
                states[i][:, k] = z[offset: offset + n]; offset += n
            if k == T:
                break
            for i, m in enumerate(self.nu):
                inputs[i][:, k] = z[offset: offset + m]; offset += m
        for i, a in enumerate(self.problem.agents):
            states[i][:, 0] = a.x0  # x_0 is data: the equality rows hold it to 1e-8; report it exactly
        return Trajectory(states, inputs)


def _start_trajectory(problem: Problem, start) -> Trajectory:
    from ._core import reference_trajectory

    if isinstance(start, Trajectory):
        return start
    if start == "reference":
        # The reference states (straight lines through the crossing: colliding) and zero inputs.
        ref = reference_trajectory(problem)
        return Trajectory([np.asarray(x) for x in ref.states], [np.zeros((a.input_dim, problem.horizon))
                                                                for a in problem.agents])
    if start == "guess":
        return cheap_guess(problem)
    raise ValueError(f"start must be 'reference', 'guess' or a Trajectory, not {start!r}")


def solve_baseline(problem: Problem, solver: str = "ipopt", start="reference",
                   options: Optional[Dict[str, object]] = None, order: str = "dynamics_first") -> BaselineResult:
    """IPOPT or FATROP (casadi) on the exact nonconvex problem from `start`.

    start: "reference" (cold: the reference states, zero inputs — infeasible), "guess" (cheap_guess:
    at rest, collision-free) or a Trajectory. options override BASELINE_IPOPT_OPTIONS /
    BASELINE_FATROP_OPTIONS (the solver's own names). FATROP gets structure_detection "auto" with
    the equality flags of every row. One thread: casadi's MUMPS is sequential and FATROP's
    BLASFEO is single-threaded; set OMP_NUM_THREADS=1 before importing (the benchmark does).
    """
    import casadi as ca

    if solver not in ("ipopt", "fatrop"):
        raise ValueError(f"solver must be 'ipopt' or 'fatrop', not {solver!r}")
    began = time.perf_counter()
    nlp = _StageNlp(problem, order)
    if solver == "ipopt":
        settings = {**BASELINE_IPOPT_OPTIONS, **(options or {})}
        cap = float(settings.get("max_wall_time", BASELINE_WALL_S))
        opts = {"print_time": False, "error_on_fail": False, **{"ipopt." + k: v for k, v in settings.items()}}
    else:
        settings = {**BASELINE_FATROP_OPTIONS, **(options or {})}
        cap = float(settings.pop("max_wall_time", BASELINE_WALL_S))
        opts = {"print_time": False, "error_on_fail": False, "structure_detection": "auto",
                "equality": nlp.equality, "debug": False,
                **{"fatrop." + k: v for k, v in settings.items()}}
    with _quiet():
        nlpsol = ca.nlpsol(f"baseline_{solver}", solver, {"x": nlp.z, "f": nlp.f, "g": nlp.g}, opts)
    build_s = time.perf_counter() - began
    guess = _start_trajectory(problem, start)
    z0 = np.clip(nlp.pack(guess), nlp.z_lower, nlp.z_upper)
    began = time.perf_counter()
    with _quiet():
        out = nlpsol(x0=z0, lbx=nlp.z_lower, ubx=nlp.z_upper, lbg=nlp.g_lower, ubg=nlp.g_upper)
    solve_s = time.perf_counter() - began
    stats = nlpsol.stats()
    status = str(stats.get("return_status", "unknown"))
    success = bool(stats.get("success", False))
    if solver == "fatrop":  # an integer code: add casadi's word for it
        status = f"{status} ({stats.get('unified_return_status', '?')})"
    if solver == "ipopt":
        success = success and status in IPOPT_SUCCESS
    if solve_s > cap:
        success, status = False, f"{status} (over the {cap:g} s cap)"
    z = np.asarray(out["x"]).ravel()
    trajectory = nlp.unpack(z)
    from .verify import verify

    check = verify(problem, trajectory)
    if not np.all(np.isfinite(z)):
        success = False
    return BaselineResult(solver=solver, start=start if isinstance(start, str) else "given", status=status,
                          success=success, verified=success and check.ok, failures=list(check.failures),
                          objective=objective(problem, trajectory), solver_objective=float(out["f"]),
                          iterations=int(stats.get("iter_count", -1)), build_s=build_s, graph_s=nlp.graph_s,
                          solve_s=solve_s, min_separation=check.min_separation, min_clearance=check.min_clearance,
                          trajectory=trajectory)


class _quiet:
    """Silences the C-level stdout of the solvers (FATROP prints its banner and statistics)."""

    def __enter__(self):
        import os, sys
        sys.stdout.flush()
        self._saved = os.dup(1)
        self._null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self._null, 1)
        return self

    def __exit__(self, *exc):
        import os
        os.dup2(self._saved, 1)
        os.close(self._saved); os.close(self._null)
        return False


__all__: Sequence[str] = ["StationarityGap", "stationarity_gap", "solve_nlp", "nlp_objective", "sphere_obstacle_rows",
                          "DEFAULT_IPOPT_OPTIONS", "IPOPT_SUCCESS",
                          "BaselineResult", "solve_baseline", "cheap_guess", "BASELINE_IPOPT_OPTIONS",
                          "BASELINE_FATROP_OPTIONS", "BASELINE_WALL_S"]
