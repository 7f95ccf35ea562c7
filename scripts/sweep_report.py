"""The Markdown summary of a sweep (scripts/sweep.py): solve rates and every status per solver,
family and N band; the stationarity gap; per-run cost; machine, date, threads and settings.

    .venv/bin/python scripts/sweep_report.py docs/sweep.csv --elapsed 1800 > docs/sweep.md   # from a CSV alone
"""
from __future__ import annotations

import collections
import csv
import math
import os
import statistics
import subprocess
import sys
from typing import Dict, List

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import sweep  # noqa: E402  (the tables and class names)


def band_of(n: int) -> str:
    for lo, hi in sweep.N_BANDS:
        if lo <= n <= hi:
            return f"{lo}–{hi}"
    return "other"


def machine_lines() -> List[str]:
    try:
        env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}  # nproc obeys it
        out = subprocess.run([os.path.join(HERE, "machine_info.sh")], capture_output=True, text=True, check=True,
                             env=env)
        return out.stdout.strip().splitlines()
    except (OSError, subprocess.CalledProcessError):
        return ["machine: unknown"]


def rate(rows: List[dict]) -> str:
    """Solved and verified over the runs on scenarios with a valid witness (the feasible ones)."""
    rows = [r for r in rows if r["class"] != sweep.WITNESS_FAILS]
    if not rows:
        return "–"
    ok = sum(r["class"] == sweep.SOLVED_OK for r in rows)
    return f"{ok}/{len(rows)} ({100.0 * ok / len(rows):.0f}%)"


def table(header: List[str], lines: List[List[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in line) + " |" for line in lines]
    return "\n".join(out) + "\n"


def number(row: dict, key: str) -> float:
    value = row.get(key, "")
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def classes_table(rows: List[dict], solvers: List[str]) -> str:
    classes = sorted({r["class"] for r in rows}, key=lambda c: (c != sweep.SOLVED_OK, c))
    lines = []
    for s in solvers:
        mine = [r for r in rows if r["solver"] == s]
        counts = collections.Counter(r["class"] for r in mine)
        lines.append([s, len(mine), rate(mine)] + [counts.get(c, 0) for c in classes])
    return table(["solver", "runs", "solve rate"] + classes, lines)


def grouped_rates(rows: List[dict], solvers: List[str], key, groups: List[str], title: str) -> str:
    lines = [[s] + [rate([r for r in rows if r["solver"] == s and key(r) == g]) for g in groups] for s in solvers]
    return table([title] + groups, lines)


def statuses_by(rows: List[dict], solvers: List[str], key, groups: List[str], title: str) -> str:
    lines = []
    for s in solvers:
        for g in groups:
            counts = collections.Counter(r["class"] for r in rows if r["solver"] == s and key(r) == g)
            if counts:
                lines.append([s, g, ", ".join(f"{c} {n}" for c, n in sorted(counts.items()))])
    return table(["solver", title, "classes"], lines)


def gap_table(rows: List[dict]) -> str:
    lines = []
    for band in [band_of(lo) for lo, _ in sweep.N_BANDS] + ["all"]:
        mine = [r for r in rows if r.get("gap_status") and (band == "all" or band_of(int(r["N"])) == band)]
        gaps = [number(r, "gap") for r in mine if not math.isnan(number(r, "gap"))]
        failed = len(mine) - len(gaps)
        if not mine:
            continue
        quantile = lambda q: sorted(gaps)[min(len(gaps) - 1, int(q * len(gaps)))] if gaps else math.nan  # noqa: E731
        lines.append([band, len(mine), failed, f"{statistics.median(gaps):.2e}" if gaps else "–",
                      f"{quantile(0.9):.2e}", f"{max(gaps):.2e}" if gaps else "–",
                      sum(g > 1e-3 for g in gaps), f"{statistics.median(number(r, 'gap_time_s') for r in mine):.2f}"])
    return table(["N band", "gaps", "IPOPT not converged", "median", "p90", "max", "> 1e-3", "IPOPT s (median)"], lines)


def wall(row: dict, run_timeout: float) -> float:
    """A run's wall time; a killed run counts its timeout."""
    w = number(row, "wall_s")
    return run_timeout if math.isnan(w) and row["class"] == sweep.KILLED else w


def cost_table(rows: List[dict], solvers: List[str], bands: List[str], run_timeout: float) -> str:
    lines = []
    for s in solvers:
        cells = [s]
        for b in bands:
            walls = [wall(r, run_timeout) for r in rows if r["solver"] == s and band_of(int(r["N"])) == b]
            walls = [w for w in walls if not math.isnan(w)]
            cells.append(f"{statistics.median(walls):.2f} / {sum(walls) / len(walls):.2f}" if walls else "–")
        total = sum(w for w in (wall(r, run_timeout) for r in rows if r["solver"] == s) if not math.isnan(w))
        cells.append(f"{total:.0f}")
        lines.append(cells)
    gaps = [number(r, "gap_time_s") for r in rows if r.get("gap_status")]
    gaps = [g for g in gaps if not math.isnan(g)]
    lines.append(["IPOPT (gap)"] + [""] * len(bands) + [f"{sum(gaps):.0f}"])
    return table(["solver"] + [f"N {b}: median / mean s" for b in bands] + ["total s"], lines)


def settings_table(solvers) -> str:
    lines = [[s.name, f"`{s.spec}`", f"`{s.sqp}`" if s.sqp else "defaults", f"`{s.admm}`" if s.admm else "–",
              s.max_agents] for s in solvers]
    return table(["solver", "spec", "SqpSettings", "AdmmSettings", "runs on N ≤"], lines)


def regenerate_command(args) -> str:
    """`make sweep` for the default run, else the command line that made this report."""
    default = (getattr(args, "out", "docs/sweep") == "docs/sweep" and not getattr(args, "solvers", "")
               and not getattr(args, "outer", "") and not getattr(args, "quick", False)
               and not getattr(args, "nlp_baselines", False))
    if default or not sys.argv[0].endswith("sweep.py"):
        return "make sweep"
    return "scripts/sweep.py " + " ".join(sys.argv[1:])


def markdown(rows: List[dict], solvers, args, elapsed: float) -> str:
    names = [s.name for s in solvers]
    bands = [band_of(lo) for lo, _ in sweep.N_BANDS]
    present_bands = [b for b in bands if any(band_of(int(r["N"])) == b for r in rows)]
    families = [f for f in sweep.FAMILIES if any(r["family"] == f for r in rows)]
    scenarios = {r["run"] for r in rows}
    bugs = [r for r in rows if r["class"] in sweep.BUG_CLASSES]
    witness = sorted({r["run"] for r in rows if r["class"] == sweep.WITNESS_FAILS}, key=int)
    false_infeasible = [r for r in rows if r["class"] == sweep.FALSE_INFEASIBLE]
    out = [f"# Sweep: {len(scenarios)} generated scenarios × solvers ({len(rows)} runs)\n",
           "Regenerate: `" + regenerate_command(args) + "` (`scripts/sweep.py`; " + ("quick: N 2–10, T 10–25" if args.quick else
           "N 2–30, T 10–40") + f", master seed {args.master_seed}). "
           "Every scenario is feasible (all agents at rest, checked in numpy), so `primal_infeasible` is a "
           "false claim. Each result is checked by `turboadmm.verify` from the problem alone: x0, dynamics "
           "(one-step residual ≤ 1e-4 relative), boxes (≤ 1e-4·max(1, |bound|)), separation ≥ d_safe − 1e-6 "
           "at every step, objective recomputed; the solver's status and checks are not trusted.\n",
           "```", *machine_lines(), f"threads: 1 per run (turbo threads=1, OMP_NUM_THREADS=1); {getattr(args, 'workers', '?')} worker "
           "process(es) running runs side by side",
           f"per-run limit: killed after {args.run_timeout:g} s (class {sweep.KILLED}); "
           f"IPOPT max_wall_time {sweep.IPOPT_WALL_S:g} s; sweep wall time {elapsed:.0f} s",
           f"outer: {args.outer or 'default'}; stationarity gap: {args.gap} verified turbo runs"
           + (" (every second scenario: even run index)" if args.gap == "half" else ""), "```\n",
           "Scenarios: families in turn, N bands in turn, then N, T, d_safe ∈ [0.5, 3] and density ∈ "
           f"{{{', '.join(str(d) for d in sweep.DENSITIES)}}} (not crossing) drawn from the master seed; "
           "scenario seed = run index.\n",
           "## Solvers and settings\n", settings_table(solvers),
           "\n## Outcome per solver\n",
           f"Bugs (solved but fails the check, false infeasible, crash, exception, witness fails): **{len(bugs)}**; "
           f"false infeasible: **{len(false_infeasible)}**. Solve rate = solved and verified / runs on scenarios "
           f"whose rest witness holds ({len(witness)} scenario(s) failed it and were not run: a generator bug"
           + (f", runs {', '.join(str(w) for w in witness[:20])}" if witness else "") + ").\n",
           classes_table(rows, names),
           "\n## Solve rate per family\n", grouped_rates(rows, names, lambda r: r["family"], families, "solver"),
           "\n## Solve rate per N band\n", grouped_rates(rows, names, lambda r: band_of(int(r["N"])), present_bands, "solver"),
           "\n## Every class per N band\n", statuses_by(rows, names, lambda r: band_of(int(r["N"])), present_bands, "N"),
           "\n## Every class per family\n", statuses_by(rows, names, lambda r: r["family"], families, "family"),
           "\n## Stationarity gap of verified turbo runs\n",
           "IPOPT (casadi) on the exact nonconvex problem from turbo's trajectory (`turboadmm.nlp.stationarity_gap`, "
           "tol 1e-8); gap = (f_turbo − f_ipopt)/|f_turbo|.\n", gap_table(rows),
           "\n## Cost per run (wall time of the whole solve, setup included)\n", cost_table(rows, names, present_bands, args.run_timeout),
           f"\nKilled runs count their {args.run_timeout:g} s limit. Runs of different solvers ran side by side on "
           f"{getattr(args, 'workers', '?')} worker(s) on a machine shared with other work: times are indicative.\n"]
    if bugs:
        out.append("\n## Bugs\n")
        out.append(table(["run", "family", "N", "T", "d_safe", "seed", "solver", "class", "checks / message"],
                         [[r["run"], r["family"], r["N"], r["T"], r["d_safe"], r["seed"], r["solver"], r["class"],
                           (r.get("checks") if r["class"] == sweep.SOLVED_BAD else r.get("message", ""))[:120]]
                          for r in bugs[:60]]))
        if len(bugs) > 60:
            out.append(f"\n… and {len(bugs) - 60} more (docs CSV).\n")
    return "\n".join(out)


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description="The Markdown of a sweep CSV (settings a CSV cannot tell as options).")
    parser.add_argument("csv")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--master-seed", type=int, default=11)
    parser.add_argument("--run-timeout", type=float, default=30.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--outer", default="")
    parser.add_argument("--gap", default="all")
    parser.add_argument("--elapsed", type=float, default=math.nan, help="the sweep's wall time, s")
    args = parser.parse_args()
    with open(args.csv) as f:
        csv_rows: List[Dict[str, str]] = list(csv.DictReader(f))
    present = [s for s in sweep.SOLVERS if any(r["solver"] == s.name for r in csv_rows)]
    sys.stdout.write(markdown(csv_rows, present, args, args.elapsed))


if __name__ == "__main__":
    main()
