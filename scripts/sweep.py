#!/usr/bin/env python3
"""make sweep / make sweep-quick: generated scenarios through every solver, each result checked
independently of the solver (turboadmm.verify, numpy), with the stationarity gap (IPOPT).

    .venv/bin/python scripts/sweep.py --out docs/sweep            # the full sweep (docs/sweep.csv, .md)
    .venv/bin/python scripts/sweep.py --quick --out build/sweep_quick --strict   # CI: exits 1 on a bug
    .venv/bin/python scripts/sweep.py --outer sqp --out docs/sweep_sqp   # SqpSettings.outer = "sqp" for all
    .venv/bin/python scripts/sweep.py --nlp-baselines --out docs/sweep_nlp  # + IPOPT/FATROP rows, N ≤ 8

Every scenario is feasible (all agents at rest is a witness, checked here in numpy too), so
primal_infeasible is a false claim. Each run is a task for one worker process, killed after
--run-timeout s; a crash or hang is a row of its own, never the end of the sweep.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import csv
import dataclasses
import math
import multiprocessing as mp
import os
import random
import sys
import threading
import time
from typing import Dict, Iterator, List, Optional

# ---------------------------------------------------------------------------------------------
# The solvers and their settings: the one table to edit (e.g. when the outer loop changes).
#   spec       backend spec (turboadmm solvers lists the keys); per-QP time limits keep runs short
#   sqp        SqpSettings fields (keyword arguments); --outer adds outer=… to each
#   admm       AdmmSettings fields for ADMM specs (None for centralized ones)
#   max_agents the solver runs on scenarios with at most this many agents (time)
# ---------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SolverSpec:
    name: str
    spec: str
    sqp: Dict[str, object]
    admm: Optional[Dict[str, object]]
    max_agents: int


SOLVERS: List[SolverSpec] = [
    # turbo: the ADMM outer loop (its default); time_limit_s bounds the whole run there
    SolverSpec("turbo", "turbo:time_limit_s=25", sqp={}, admm={"threads": 1}, max_agents=30),
    SolverSpec("osqp", "osqp:time_limit_s=5", sqp={}, admm=None, max_agents=30),
    SolverSpec("hpipm", "hpipm", sqp={}, admm=None, max_agents=8),
    SolverSpec("proxqp", "proxqp", sqp={}, admm=None, max_agents=8),
    SolverSpec("piqp", "piqp", sqp={}, admm=None, max_agents=8),
]
QUICK_SOLVERS = ("turbo", "osqp")

# --nlp-baselines (off by default): IPOPT / FATROP (casadi) on the exact problem from scratch
# (turboadmm.nlp.solve_baseline; docs/nlp_baselines.md), cold from the reference or from rest.
# spec "nlp:SOLVER:START"; third-party solvers, so their failures are classes of their own,
# never counted as bugs of ours.
NLP_SOLVERS: List[SolverSpec] = [
    SolverSpec(f"{solver}-{label}", f"nlp:{solver}:{start}", sqp={}, admm=None, max_agents=8)
    for solver in ("ipopt", "fatrop") for start, label in (("reference", "cold"), ("guess", "rest"))
]
NLP_NOT_CONVERGED, NLP_FAILS_CHECK = "nlp_not_converged", "nlp_converged_fails_check"

FAMILIES = ("crossing", "swap", "corridor", "grid", "random3d", "hetero", "swaps")
# Families the sweep leaves out, and why: its list (and docs/sweep.csv) stays what it was.
NOT_SWEPT = {
    "swaps3d": "3-D is swept by random3d; added after the sweep's scenario list was fixed",
    "warehouse": "obstacles: the solvers do not keep them yet (a trajectory through a shelf is not 'solved')",
}
DENSITY_FAMILIES = ("swap", "corridor", "grid", "random3d", "hetero", "swaps")  # crossing has none
N_BANDS = ((2, 8), (9, 16), (17, 30))
DENSITIES = (0.5, 1.0, 1.5, 2.0)
IPOPT_WALL_S = 60.0  # per stationarity gap
NLP_WALL_S = 25.0    # IPOPT's max_wall_time in an --nlp-baselines run (the worker dies at --run-timeout)

# Classes of a run (the CSV's `class`): the first two for solved runs, then every other status.
SOLVED_OK, SOLVED_BAD, FALSE_INFEASIBLE = "solved_verified", "solved_fails_check", "false_infeasible"
KILLED, CRASH, EXCEPTION = "killed_timeout", "crash", "exception"
WITNESS_FAILS = "witness_fails"  # the scenario's own certificate fails: not run (a generator bug)
BUG_CLASSES = (SOLVED_BAD, FALSE_INFEASIBLE, CRASH, EXCEPTION, WITNESS_FAILS)


@dataclasses.dataclass(frozen=True)
class Scenario:
    index: int
    family: str
    agents: int
    horizon: int
    d_safe: float
    density: float
    seed: int


def uniform_int(rng: random.Random, lo: int, hi: int) -> int:
    """lo..hi from random() only: the one part of `random` that is stable across Python versions."""
    return lo + min(hi - lo, int(rng.random() * (hi - lo + 1)))


def scenarios(count: int, quick: bool, master_seed: int) -> Iterator[Scenario]:
    """Families in turn, N bands in turn (so every family meets every band), the rest drawn."""
    rng = random.Random(master_seed)
    bands = ((2, 10),) if quick else N_BANDS
    horizons = (10, 25) if quick else (10, 40)
    for k in range(count):
        family = FAMILIES[k % len(FAMILIES)]
        lo, hi = bands[(k // len(FAMILIES)) % len(bands)]
        agents = uniform_int(rng, lo, hi)
        horizon = uniform_int(rng, *horizons)
        d_safe = round(0.5 + 2.5 * rng.random(), 2)
        density = DENSITIES[uniform_int(rng, 0, len(DENSITIES) - 1)] if family in DENSITY_FAMILIES else 1.0
        yield Scenario(k, family, agents, horizon, d_safe, density, seed=k)


# ------------------------------------------------------------------------------ worker side
def make_problem(s: Scenario):
    import turboadmm as ta

    options = ta.FamilyOptions(horizon=s.horizon, d_safe=s.d_safe, density=s.density)
    return ta.make_scenario(s.family, s.agents, s.seed, options)


def settings_object(cls, fields: Dict[str, object]):
    """cls(**fields), an enum-valued field also given by its str() name (e.g. outer="sqp")."""
    import turboadmm as ta

    obj = cls()
    for key, value in fields.items():
        current = getattr(obj, key)  # AttributeError: the field does not exist (yet)
        if isinstance(value, str) and not isinstance(current, str):
            enum = type(current)
            matches = [v for v in enum.__members__.values() if str(v) == value or v.name == value]
            if not matches:
                raise ValueError(f"{cls.__name__}.{key}: no value '{value}' in {list(enum.__members__)}")
            value = matches[0]
        setattr(obj, key, value)
    return obj


def admm_iterations(result) -> int:
    """ADMM iterations of the whole solve (0 for centralized solvers)."""
    if hasattr(result, "admm_iterations"):  # a result type that counts them itself
        return int(result.admm_iterations)
    return sum(int(info.iterations) for info in result.admm)


def solve_task(s: Scenario, solver: SolverSpec, cache: dict) -> dict:
    import turboadmm as ta
    from turboadmm.verify import verify

    problem = make_problem(s)
    witness = ta.rest_witness_failure(problem) or verify(problem, ta.rest_trajectory(problem)).summary()
    if witness != "ok":  # the generator's promise is broken: a bug, but not the solver's
        return {"status": "not_run", "class": WITNESS_FAILS, "verified": False, "message": witness[:200]}
    if solver.spec.startswith("nlp:"):
        return nlp_task(problem, solver)
    row: dict = {}
    sqp = settings_object(ta.SqpSettings, solver.sqp)
    admm = settings_object(ta.AdmmSettings, solver.admm) if solver.admm is not None else None
    began = time.perf_counter()
    engine = ta.Solver(solver.spec, sqp, admm)
    engine.setup(problem)
    result = engine.solve()
    wall = time.perf_counter() - began
    check = verify(problem, result.trajectory, result.objective)
    status = str(result.status)
    if status == "solved":
        row["class"] = SOLVED_OK if check.ok else SOLVED_BAD
    else:
        row["class"] = FALSE_INFEASIBLE if status == "primal_infeasible" else status
    cache.clear()
    cache["trajectory"] = (s.index, solver.name, result.trajectory)
    row.update(status=status, verified=check.ok, checks=check.summary(), objective=check.objective,
               solver_objective=result.objective, min_separation=check.min_separation,
               dynamics_residual=check.dynamics_residual, rollout_deviation=check.rollout_deviation,
               box_excess=check.box_excess, sqp_iterations=result.iterations,
               admm_iterations=admm_iterations(result), wall_s=wall, solve_time_s=result.solve_time_s,
               message=result.message[:200])
    return row


def nlp_task(problem, solver: SolverSpec) -> dict:
    """An NLP baseline run (IPOPT's own wall-time cap a little under the worker's timeout)."""
    from turboadmm.nlp import solve_baseline

    _, name, start = solver.spec.split(":")
    options = {"max_wall_time": NLP_WALL_S} if name == "ipopt" else {}
    began = time.perf_counter()
    b = solve_baseline(problem, name, start, options)
    wall = time.perf_counter() - began
    cls = SOLVED_OK if b.verified else (NLP_FAILS_CHECK if b.success else NLP_NOT_CONVERGED)
    return {"status": b.status, "class": cls, "verified": b.verified, "checks": "; ".join(b.failures) or "ok",
            "objective": b.objective, "solver_objective": b.solver_objective, "min_separation": b.min_separation,
            "sqp_iterations": b.iterations, "wall_s": wall, "solve_time_s": b.solve_s,
            "message": f"build {b.build_s:.3f} s; {b.status}"[:200]}


def gap_task(s: Scenario, solver: SolverSpec, cache: dict) -> dict:
    from turboadmm.nlp import stationarity_gap

    index, name, trajectory = cache["trajectory"]
    assert (index, name) == (s.index, solver.name), "gap asked for a run this worker did not solve"
    g = stationarity_gap(make_problem(s), trajectory, {"max_wall_time": IPOPT_WALL_S})
    return {"gap": g.gap, "gap_status": g.status, "gap_time_s": g.time_s,
            "ipopt_objective": g.ipopt_objective, "ipopt_min_separation": g.ipopt_min_separation}


def worker_main(connection) -> None:
    cache: dict = {}
    tasks = {"solve": solve_task, "gap": gap_task}
    while True:
        message = connection.recv()
        if message is None:
            return
        kind, s, solver = message
        try:
            connection.send(("ok", tasks[kind](s, solver, cache)))
        except Exception as error:  # noqa: BLE001 - every exception is a result row
            connection.send(("exception", f"{type(error).__name__}: {error}"[:300]))


# ------------------------------------------------------------------------------ parent side
class Worker:
    """One worker process; a task that outlives its timeout kills it (a fresh one takes over)."""

    def __init__(self):
        self.context = mp.get_context("spawn")  # no forked OpenMP state
        self.process = None

    def start(self):
        self.connection, child = self.context.Pipe()
        self.process = self.context.Process(target=worker_main, args=(child,), daemon=True)
        self.process.start()
        child.close()

    def run(self, kind: str, s: Scenario, solver: SolverSpec, timeout: float):
        """("ok", row) | ("exception", text) | (KILLED, text) | (CRASH, text)."""
        if self.process is None or not self.process.is_alive():
            self.start()
        self.connection.send((kind, s, solver))
        try:
            if self.connection.poll(timeout):
                return self.connection.recv()
        except EOFError:
            pass
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
            self.process = None
            return KILLED, f"killed after {timeout:g} s"
        code = self.process.exitcode
        self.process = None
        return CRASH, f"worker died, exit code {code}"

    def stop(self):
        if self.process is not None and self.process.is_alive():
            self.connection.send(None)
            self.process.join(5)


COLUMNS = ["run", "family", "N", "T", "d_safe", "density", "seed", "solver", "status", "class", "verified",
           "checks", "objective", "solver_objective", "min_separation", "dynamics_residual", "rollout_deviation",
           "box_excess", "sqp_iterations", "admm_iterations", "wall_s", "solve_time_s", "gap", "gap_status",
           "gap_time_s", "ipopt_objective", "ipopt_min_separation", "message"]


def wants_gap(s: Scenario, solver: SolverSpec, row: dict, gap_rule: str) -> bool:
    """The stationarity gap for verified turbo runs: all, every second scenario, or none."""
    if solver.name != "turbo" or row.get("class") != SOLVED_OK or gap_rule == "none":
        return False
    return gap_rule == "all" or s.index % 2 == 0


def run_job(args, s: Scenario, solver: SolverSpec, worker: Worker) -> dict:
    """One scenario through one solver (and the gap when wanted) in `worker`: one CSV row."""
    base = {"run": s.index, "family": s.family, "N": s.agents, "T": s.horizon, "d_safe": s.d_safe,
            "density": s.density, "seed": s.seed, "solver": solver.name}
    kind, payload = worker.run("solve", s, solver, args.run_timeout)
    if kind != "ok":
        wall = args.run_timeout if kind == KILLED else math.nan
        return {**base, "status": kind, "class": kind, "verified": False, "wall_s": wall, "message": payload}
    row = {**base, **payload}
    if wants_gap(s, solver, row, args.gap):
        gap_kind, gap = worker.run("gap", s, solver, IPOPT_WALL_S + 30)
        row.update(gap if gap_kind == "ok" else {"gap": math.nan, "gap_status": f"{gap_kind}: {gap}"})
    return row


def run_sweep(args, solvers: List[SolverSpec]) -> List[dict]:
    """Every (scenario, solver) job on args.workers worker processes; rows in job order."""
    jobs = [(s, solver) for s in scenarios(args.count, args.quick, args.master_seed)
            for solver in solvers if s.agents <= solver.max_agents]
    local = threading.local()
    workers: List[Worker] = []
    lock = threading.Lock()
    began = time.perf_counter()

    def job(item):
        if not hasattr(local, "worker"):
            local.worker = Worker()
            with lock:
                workers.append(local.worker)
        s, solver = item
        row = run_job(args, s, solver, local.worker)
        if args.progress:
            print(f"[{time.perf_counter() - began:7.1f} s] run {s.index:4d} {s.family:9s} N={s.agents:2d} "
                  f"T={s.horizon:2d} {solver.name:7s} {row['class']:20s} "
                  f"{row.get('wall_s', math.nan):7.2f} s gap {row.get('gap', '')}", file=sys.stderr, flush=True)
        return row

    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.workers) as pool:
            return list(pool.map(job, jobs))
    finally:
        for w in workers:
            w.stop()


def write_csv(rows: List[dict], path: str) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


def chosen_solvers(args) -> List[SolverSpec]:
    names = args.solvers.split(",") if args.solvers else [s.name for s in SOLVERS if not args.quick or s.name in QUICK_SOLVERS]
    table = {s.name: s for s in SOLVERS}
    unknown = [n for n in names if n not in table]
    if unknown:
        raise SystemExit(f"sweep.py: unknown solver(s) {unknown}; the table has {list(table)}")
    chosen = [table[n] for n in names]
    if getattr(args, "nlp_baselines", False):
        chosen += NLP_SOLVERS
    if args.outer:
        chosen = [dataclasses.replace(s, sqp={**s.sqp, "outer": args.outer}) for s in chosen]
    return chosen


def check_settings(solvers: List[SolverSpec]) -> None:
    """Every row of the table builds (e.g. --outer names a field that exists), before any run."""
    import turboadmm as ta

    for s in solvers:
        if s.spec.startswith("nlp:"):
            continue  # not a backend: turboadmm.nlp (casadi)
        try:
            settings_object(ta.SqpSettings, s.sqp)
            if s.admm is not None:
                settings_object(ta.AdmmSettings, s.admm)
            ta.Solver(s.spec, ta.SqpSettings(), None)
        except (AttributeError, ValueError, TypeError) as error:
            raise SystemExit(f"sweep.py: solver '{s.name}': {error}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--count", type=int, default=None, help="scenarios (default 504; --quick 200)")
    parser.add_argument("--quick", action="store_true", help="small scenarios (N 2–10, T 10–25), turbo and osqp")
    parser.add_argument("--solvers", default="", help="comma-separated names from the SOLVERS table")
    parser.add_argument("--outer", default="", help="SqpSettings.outer for every solver (e.g. admm | sqp)")
    parser.add_argument("--gap", choices=("all", "half", "none"), default="all",
                        help="stationarity gap of verified turbo runs: all, every second scenario, none")
    parser.add_argument("--run-timeout", type=float, default=30.0, help="a run is killed after this, s")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (runs in parallel)")
    parser.add_argument("--master-seed", type=int, default=11)
    parser.add_argument("--out", required=True, help="output prefix: writes PREFIX.csv and PREFIX.md")
    parser.add_argument("--strict", action="store_true",
                        help="exit 1 on a solved run failing the check, a false infeasible, a crash or exception")
    parser.add_argument("--progress", action="store_true", help="one line per run on stderr")
    parser.add_argument("--nlp-baselines", action="store_true",
                        help="also IPOPT / FATROP (casadi) on the exact problem, cold and from rest, N ≤ 8")
    args = parser.parse_args()
    if args.count is None:
        args.count = 200 if args.quick else 504
    solvers = chosen_solvers(args)
    check_settings(solvers)
    os.environ["OMP_NUM_THREADS"] = "1"  # inherited by the worker: every solver on one core
    began = time.perf_counter()
    rows = run_sweep(args, solvers)
    elapsed = time.perf_counter() - began
    write_csv(rows, args.out + ".csv")
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import sweep_report

    with open(args.out + ".md", "w") as f:
        f.write(sweep_report.markdown(rows, solvers, args, elapsed))
    bugs = [r for r in rows if r["class"] in BUG_CLASSES]
    print(f"sweep.py: {len(rows)} runs in {elapsed:.0f} s; {sum(r['class'] == SOLVED_OK for r in rows)} solved and "
          f"verified; {len(bugs)} bug(s); {args.out}.csv, {args.out}.md")
    for r in bugs:
        print(f"  BUG {r['class']}: run {r['run']} {r['family']} N={r['N']} T={r['T']} d_safe={r['d_safe']} "
              f"seed={r['seed']} {r['solver']}: {r.get('checks') or r.get('message', '')}")
    return 1 if args.strict and bugs else 0


if __name__ == "__main__":
    sys.exit(main())
