#!/usr/bin/env python3
"""The NLP baselines users would pick instead (BENCHMARKS.md: "compare algorithms"): IPOPT and
FATROP (casadi) on the exact nonconvex problem, cold from the reference and from a cheap
collision-free guess (all agents at rest), next to turbo on crossing-N — one thread each.

    .venv/bin/python scripts/bench_nlp.py --out docs/nlp_baselines [--agents 2,6,14 --seeds 5 --cap-s 120]

Writes PREFIX.csv (one row per run) and PREFIX.md (summary). Per seed the runs are interleaved:
turbo, then cold IPOPT (monotone, adaptive barrier) and FATROP, then the same three from the guess. Each baseline run is
a forked worker process killed at the wall-time cap (FATROP has no time option): a killed run
is a failure, never timed. A run counts as solved only when the solver says it converged and
turboadmm.verify passes on its trajectory (collision-free at r_i + r_j, dynamics, boxes).
"""
from __future__ import annotations

import os

# One thread for every BLAS / OpenMP pool before numpy and casadi load (MUMPS in casadi's
# IPOPT is the sequential build; FATROP's BLASFEO is single-threaded).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import csv  # noqa: E402
import math  # noqa: E402
import multiprocessing as mp  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import turboadmm as ta  # noqa: E402
from turboadmm import nlp  # noqa: E402
from turboadmm.verify import verify  # noqa: E402

TURBO_SPEC = "turbo:threads=1"
# (row name, solver, start, options over turboadmm.nlp's defaults). IPOPT twice: its default
# monotone barrier, and mu_strategy adaptive (2.5–4× fewer iterations from rest, mixed cold):
# the baselines are tuned, and the target check takes the faster of each.
VARIANTS = (("ipopt", "ipopt", {}), ("ipopt-adaptive", "ipopt", {"mu_strategy": "adaptive"}), ("fatrop", "fatrop", {}))
BASELINES = tuple((name, solver, start, options) for start in ("reference", "guess") for name, solver, options in VARIANTS)
FIELDS = ["scenario", "N", "seed", "solver", "start", "status", "verified", "iterations", "build_s", "solve_s",
          "objective", "min_clearance", "failures"]


def turbo_row(n: int, seed: int) -> dict:
    problem = ta.make_crossing(n, seed=seed)
    began = time.perf_counter()
    solver = ta.Solver(TURBO_SPEC)
    solver.setup(problem)
    build_s = time.perf_counter() - began
    began = time.perf_counter()
    result = solver.solve()
    solve_s = time.perf_counter() - began
    check = verify(problem, result.trajectory, result.objective)
    return {"scenario": f"crossing-{n}", "N": n, "seed": seed, "solver": "turbo", "start": "-",
            "status": str(result.status), "verified": bool(result.solved and check.ok),
            "iterations": result.iterations, "build_s": build_s, "solve_s": solve_s, "objective": result.objective,
            "min_clearance": check.min_clearance, "failures": "; ".join(check.failures)}


def _baseline_worker(conn, n, seed, solver, start, options, cap_s):
    problem = ta.make_crossing(n, seed=seed)
    options = {**options, **({"max_wall_time": cap_s} if solver == "ipopt" else {})}
    failures = []
    if start == "guess":
        guess_check = verify(problem, nlp.cheap_guess(problem))
        failures = [f"guess: {f}" for f in guess_check.failures]
    b = nlp.solve_baseline(problem, solver, start, options)
    conn.send({"status": b.status, "verified": b.verified, "iterations": b.iterations, "build_s": b.build_s,
               "solve_s": b.solve_s, "objective": b.objective, "min_clearance": b.min_clearance,
               "failures": "; ".join(failures + b.failures)})
    conn.close()


def baseline_row(n: int, seed: int, name: str, solver: str, start: str, options: dict, cap_s: float) -> dict:
    row = {"scenario": f"crossing-{n}", "N": n, "seed": seed, "solver": name, "start": start}
    receive, send = mp.Pipe(duplex=False)
    worker = mp.get_context("fork").Process(target=_baseline_worker,
                                            args=(send, n, seed, solver, start, options, cap_s))
    began = time.perf_counter()
    worker.start()
    send.close()
    # The cap bounds the solve; graph building (seconds at N = 14) gets its own allowance.
    if receive.poll(cap_s + 60.0):
        try:
            row.update(receive.recv())
        except EOFError:
            row.update(status="crashed", verified=False)
    else:
        worker.kill()
        row.update(status=f"killed at {time.perf_counter() - began:.0f} s (cap {cap_s:g} s)", verified=False)
    worker.join()
    if not row.get("verified") and "solve_s" in row and row["solve_s"] > cap_s:
        row["status"] += f" (over the {cap_s:g} s cap)"
    return row


def median(values):
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return statistics.median(values) if values else math.nan


def machine_lines() -> str:
    here = os.path.dirname(os.path.abspath(__file__))
    # Without the thread variables: nproc honours OMP_NUM_THREADS and would report 1 core.
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    return subprocess.run([os.path.join(here, "machine_info.sh")], capture_output=True, text=True, env=env).stdout.strip()


EQUAL_OBJECTIVE_PCT = 0.1  # "equal objective": a baseline at most 0.1 % below turbo (turbo stops at a 1e-4 change)


def target_check(n: int, t_solve: float, stats: dict) -> list:
    """The issue's targets: ≥ 100× vs the faster cold NLP solver, ≥ 50× vs IPOPT from rest, equal or better objective."""
    lines = [f"\n## Target check at crossing-{n} (solve time, medians of solved runs)\n",
             f"'Equal or better objective': the baseline's median objective is at most {EQUAL_OBJECTIVE_PCT} % below "
             "turbo's on the same seeds (turbo stops at a 1e-4 relative change; IPOPT polishing turbo's point gains "
             "0.03–0.05 %, docs/stationarity_gap.md).\n"]

    def verdict(what, key_stats, target):
        solved, runs, solve, rel = key_stats
        if not solved:
            return f"- {what}: no run solved ({solved}/{runs}) — no ratio; turbo solved, it did not."
        ratio = solve / t_solve
        fast, good = ratio >= target, rel >= -EQUAL_OBJECTIVE_PCT
        word = "met" if fast and good else "not met"
        why = [] if fast and good else (["speed" if not fast else ""] + ["objective" if not good else ""])
        why = " and ".join(w for w in why if w)
        return (f"- {what} ≥ {target}× at equal or better objective: **{word}**{' (' + why + ')' if why else ''} — "
                f"{ratio:.0f}× ({t_solve:.4f} s vs {solve:.3f} s); its objective {rel:+.2f} % vs turbo; "
                f"solved {solved}/{runs}.")

    def fastest(keys):
        solved = [(k, stats[k]) for k in keys if stats[k][0]]
        return min(solved, key=lambda item: item[1][2]) if solved else None

    names = {"ipopt": "IPOPT", "ipopt-adaptive": "IPOPT adaptive", "fatrop": "FATROP"}
    best = fastest([(v[0], "reference") for v in VARIANTS])
    if best:
        lines.append(verdict(f"turbo vs the fastest cold solver ({names[best[0][0]]})", best[1], 100))
    else:
        lines.append("- cold IPOPT / FATROP: no run solved — no ratio.")
    best = fastest([("ipopt", "guess"), ("ipopt-adaptive", "guess")])
    if best:
        lines.append(verdict(f"turbo vs IPOPT from rest (faster variant: {names[best[0][0]]})", best[1], 50))
    else:
        lines.append("- IPOPT from rest: no run solved — no ratio.")
    lines.append(verdict("(not a target) turbo vs FATROP from rest", stats[("fatrop", "guess")], 50))
    lines.append("- Graph building (the build column) is outside the solve ratios: a user who reuses one nlpsol "
                 "for many solves pays it once, so the solve-only ratio is the conservative one.")
    return lines


def summary(rows, args, machine: str, load: str) -> str:
    import casadi

    label = {("turbo", "-"): "turbo (1 thread)", ("ipopt", "reference"): "IPOPT cold",
             ("ipopt-adaptive", "reference"): "IPOPT adaptive cold", ("fatrop", "reference"): "FATROP cold",
             ("ipopt", "guess"): "IPOPT from rest", ("ipopt-adaptive", "guess"): "IPOPT adaptive from rest",
             ("fatrop", "guess"): "FATROP from rest"}
    out = ["# NLP baselines: IPOPT and FATROP on the exact problem, next to turbo\n",
           "Regenerated by `scripts/bench_nlp.py` (hooked into `make bench` via `scripts/bench.sh`). "
           "crossing-N, seeds 0…%d, per seed interleaved: turbo (`%s`), then IPOPT and FATROP (casadi %s) on the "
           "exact nonconvex problem (`turboadmm.nlp.solve_baseline`: ‖p_i − p_j‖² ≥ (r_i + r_j)² for every pair and "
           "t = 1..T, boxes as bounds, dynamics as equalities, one stage-wise NLP for both), started **cold** "
           "(the reference states — straight lines through the crossing, colliding — and zero inputs) or **from rest** "
           "(`cheap_guess`: every agent at rest at its start, x_t = x0, u = 0 — collision-free by construction for "
           "the built-in families and checked by `turboadmm.verify` in every run; the guess a user has without any "
           "solver)." % (args.seeds - 1, TURBO_SPEC, casadi.__version__),
           "",
           "Settings: IPOPT tol 1e-6, constr_viol_tol 1e-8, acceptable_iter 0, max_iter 3000, max_wall_time %g s, "
           "MUMPS (sequential), exact Hessian, run twice: its default monotone barrier and `mu_strategy adaptive` "
           "(*IPOPT adaptive*); FATROP tol 1e-6, constr_viol_tol 1e-8, acceptable_iter 0, max_iter 3000, "
           "structure_detection auto with the equality flags (rows per stage: dynamics, then that stage's collision "
           "rows), no time option: the worker process is killed at %g s + 60 s for graph building. "
           "(FATROP at tol 1e-8 stopped on crossing-2 at iteration 17 with code 1 at inf_du ~2e-7: a stall at the "
           "noise level, so 1e-6 for both.) turbo: its defaults (objective change < 1e-4, collision-free at 1e-6). "
           "One thread everywhere: OMP/OPENBLAS/MKL_NUM_THREADS=1, one process at a time. Where the baselines' time "
           "goes (measured once, crossing-14 seed 2 from rest): casadi's function evaluations are < 3 %% of it "
           "(FATROP 0.27 s of 9.7 s, IPOPT 0.12 s of 13.4 s); the rest is the solvers' own linear algebra (the casadi "
           "wheel's MUMPS and BLASFEO, generic target)." % (args.cap_s, args.cap_s),
           "",
           "A run is **solved** only if the solver reports convergence *and* `turboadmm.verify` passes on its "
           "trajectory (collision-free at r_i + r_j within 1e-6, dynamics, boxes); failures are never timed. "
           "**build** = casadi SX graph + `nlpsol` creation (turbo: `Solver()` + `setup()`); **solve** = the solver "
           "call alone (turbo: `solve()`). Ratios are of medians over solved runs; *objective vs turbo* is the median "
           "over seeds where both solved of (f − f_turbo)/|f_turbo| (positive: worse than turbo). Solvers land in "
           "different local minima; this is reported, not an accuracy measure (BENCHMARKS.md).",
           "", "```", machine, f"load before the run: {load}", "```", "",
           "| N | solver | solved/runs | median solve s | median build s | solve ÷ turbo | (build+solve) ÷ turbo | "
           "median objective vs turbo | median iterations |",
           "|---|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for n in sorted({r["N"] for r in rows}):
        mine = [r for r in rows if r["N"] == n]
        turbo = {r["seed"]: r for r in mine if r["solver"] == "turbo" and r["verified"]}
        t_solve = median([r["solve_s"] for r in turbo.values()])
        t_total = median([r["solve_s"] + r["build_s"] for r in turbo.values()])
        stats = {}
        for key in label:
            runs = [r for r in mine if (r["solver"], r["start"]) == key]
            ok = [r for r in runs if r["verified"]]
            solve = median([r["solve_s"] for r in ok])
            total = median([r["solve_s"] + r["build_s"] for r in ok])
            rel = median([100.0 * (r["objective"] - turbo[r["seed"]]["objective"]) / abs(turbo[r["seed"]]["objective"])
                          for r in ok if r["seed"] in turbo])
            stats[key] = (len(ok), len(runs), solve, rel)
            out.append(f"| {n} | {label[key]} | {len(ok)}/{len(runs)} | {solve:.4f} | "
                       f"{median([r['build_s'] for r in ok]):.3f} | {solve / t_solve:.1f}× | {total / t_total:.1f}× | "
                       f"{rel:+.2f} % | {median([r['iterations'] for r in ok]):.0f} |")
        if n == max(r["N"] for r in rows):
            verdicts = target_check(n, t_solve, stats)
    out += verdicts
    out += ["\n## Per run\n", "| scenario | seed | solver | start | status | verified | iterations | build s | "
            "solve s | objective | min clearance |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['scenario']} | {r['seed']} | {r['solver']} | {r['start']} | {r['status']} | "
                   f"{'yes' if r['verified'] else 'no'} | {r.get('iterations', '')} | {r.get('build_s', math.nan):.3f} | "
                   f"{r.get('solve_s', math.nan):.4f} | {r.get('objective', math.nan):.6f} | "
                   f"{r.get('min_clearance', math.nan):.2e} |")
    return "\n".join(out) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agents", default="2,6,14")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--cap-s", type=float, default=120.0, help="wall-time cap per baseline solve")
    parser.add_argument("--out", required=True, help="output prefix: PREFIX.csv and PREFIX.md")
    parser.add_argument("--progress", action="store_true")
    args = parser.parse_args()
    machine = machine_lines()
    load = open("/proc/loadavg").read().strip()
    rows = []
    with open(args.out + ".csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        writer.writeheader()
        for n in (int(a) for a in args.agents.split(",")):
            for seed in range(args.seeds):
                for row in [turbo_row(n, seed)] + [baseline_row(n, seed, *b, args.cap_s) for b in BASELINES]:
                    rows.append(row)
                    writer.writerow(row)
                    f.flush()
                    if args.progress:
                        print(f"crossing-{n} seed {seed} {row['solver']:6} {row['start']:9} {row['status']:28} "
                              f"verified={row['verified']} solve {row.get('solve_s', math.nan):8.3f} s "
                              f"f {row.get('objective', math.nan):.4f}", file=sys.stderr, flush=True)
    with open(args.out + ".md", "w") as f:
        f.write(summary(rows, args, machine, load))
    print(f"bench_nlp.py: {len(rows)} runs; {args.out}.csv, {args.out}.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
