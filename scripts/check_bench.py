#!/usr/bin/env python3
"""Smoke check of a bench_compare CSV (make bench-quick, run by CI): every requested solver
ran (or is unavailable here: MOSEK without a licence), and every run reported as solved is collision-free. It never looks at a time.

    python3 scripts/check_bench.py build/bench-quick.csv --solvers turbo,osqp,... --d-safe 2
"""
import argparse
import csv
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("csv")
    ap.add_argument("--solvers", required=True)
    ap.add_argument("--d-safe", type=float, default=2.0)
    a = ap.parse_args()
    rows = list(csv.DictReader(open(a.csv, newline="")))
    problems = []
    for solver in a.solvers.split(","):
        mine = [r for r in rows if r["solver"] == solver]
        ran = [r for r in mine if not r["status"].startswith("skipped")]
        if mine and all(r["status"] == "skipped_unavailable" for r in mine):
            print(f"check_bench: {solver} unavailable here (no library or licence; reason in the bench log)")
        elif not ran:
            problems.append(f"{solver}: no run")
    for r in rows:
        if r["status"] == "solved" and float(r["min_separation"]) < a.d_safe - 1e-6:
            problems.append(f"{r['solver']} {r['scenario']} seed {r['seed']}: solved but min separation "
                            f"{r['min_separation']} < d_safe")
    solved = sum(r["status"] == "solved" for r in rows)
    print(f"check_bench: {len(rows)} runs, {solved} solved, {len(rows) - solved} not "
          f"(statuses: {sorted({r['status'] for r in rows})})")
    for p in problems:
        print("check_bench: FAIL " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
