"""docs/scale.md from docs/scale.csv (scripts/bench_scale.sh): per condition, threads and N the
solved runs (verified by the problem's own checks; others are counted, never timed), median solve
time, iterations, pairs and active copies, peak memory; the fitted exponent of median time vs N
(least squares on log-log) from N = 50 on."""
from __future__ import annotations

import argparse
import csv
import math
import statistics
from collections import defaultdict
from typing import Dict, List, Tuple


def fit_exponent(points: List[Tuple[float, float]]) -> float:
    """Slope of log(time) against log(N): time ∝ N^slope."""
    if len(points) < 2:
        return math.nan
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(t) for _, t in points]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("csv")
    parser.add_argument("--machine", default="")
    parser.add_argument("--loads", default="")
    parser.add_argument("--fit-from", type=int, default=50)
    args = parser.parse_args()
    groups: Dict[Tuple[str, int, int], List[dict]] = defaultdict(list)
    with open(args.csv) as f:
        for row in csv.DictReader(f):
            groups[(row["condition"], int(row["threads"]), int(row["N"]))].append(row)

    print("# Scale: turbo on hundreds of agents")
    print()
    print("Regenerate: `make bench-scale` (scripts/bench_scale.sh, program bench/bench_scale.cpp; one CSV row")
    print("per run in docs/scale.csv). Family `swaps`: random starts in a square at constant density")
    print("((3 d_safe)² per agent), neighbours within two start spacings matched in pairs that trade places —")
    print("a head-on meeting per pair, constant work per agent whatever N. T = 20, dt = 1 s, d_safe = 2 m,")
    print("|v| ≤ 2 m/s, |a| ≤ 1 m/s²; every pair listed (N(N−1)/2). Solver `turbo`, the ADMM outer loop at its")
    print("defaults (ρ 5, α 1.8, eps_abs 1e-4, re-linearized every 10 iterations, Anderson memory 5), one")
    print("process per run (peak memory = the run's), time = the whole solve, setup included. A run counts")
    print("as solved only if its trajectory passes the problem's checks (every pair's distance, dynamics,")
    print("boxes), recomputed by the benchmark; failed runs are counted and never timed.")
    print()
    print("```")
    print(args.machine)
    if args.loads:
        print("load average (1/5/15 min) at the " + args.loads)
    print("```")
    print()
    print("| condition | threads | N | solved | time ms median (min–max) | ADMM its median | pairs | active copies median | peak MB |")
    print("|---|---|---|---|---|---|---|---|---|")
    fits: Dict[Tuple[str, int], List[Tuple[float, float]]] = defaultdict(list)
    for (condition, threads, n), rows in sorted(groups.items()):
        solved = [r for r in rows if r["verified"] == "1"]
        statuses = sorted({r["status"] for r in rows if r["verified"] != "1"})
        count = f"{len(solved)}/{len(rows)}" + (f" ({', '.join(statuses)})" if statuses else "")
        if not solved:
            print(f"| {condition} | {threads} | {n} | {count} | — | — | — | — | — |")
            continue
        times = [1e3 * float(r["solve_s"]) for r in solved]
        its = [float(r["admm_iterations"]) for r in solved]
        active = [float(r["active_copies"]) for r in solved]
        memory = max(float(r["max_rss_mb"]) for r in rows if r["max_rss_mb"])
        median = statistics.median(times)
        if n >= args.fit_from:
            fits[(condition, threads)].append((n, median))
        print(f"| {condition} | {threads} | {n} | {count} | {median:.1f} ({min(times):.1f}–{max(times):.1f}) | "
              f"{statistics.median(its):.0f} | {solved[0]['pairs']} | {statistics.median(active):.0f} | {memory:.0f} |")
    print()
    print(f"Fitted exponent of the median time vs N (time ∝ N^k, least squares on log-log, N ≥ {args.fit_from}):")
    print()
    for (condition, threads), points in sorted(fits.items()):
        print(f"- {condition}, {threads} thread{'s' if threads > 1 else ''}: k = {fit_exponent(points):.2f} "
              f"(N = {', '.join(str(int(n)) for n, _ in points)})")


if __name__ == "__main__":
    main()
