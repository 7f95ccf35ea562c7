#!/usr/bin/env bash
# make bench-quick (CI smoke test, ~1 min): two sizes, three seeds, every solver; checks that
# each solver ran and that every run reported as solved is collision-free. Never a time.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
SOLVERS=${SOLVERS:-turbo,turbo@sqp,hotstart,base,osqp,proxqp,piqp,hpipm,hpipm:mode=speed_abs,hpipm:mode=robust,qpoases,mosek}
"$B/bench/bench_compare" --agents 2,4 --seeds 3 --threads-list 1,2 --solvers "$SOLVERS" \
  --csv "$B/bench-quick.csv" 2> >(grep -v " seed " >&2)
.venv/bin/python scripts/check_bench.py "$B/bench-quick.csv" --solvers "$SOLVERS"
.venv/bin/python scripts/bench_report.py "$B/bench-quick.csv" --out "$B/bench-quick" >/dev/null
