#!/usr/bin/env bash
# make bench: every figure of docs/benchmarks.md and docs/ablation.md, from a built tree.
# About 15–30 min on the 2-core reference machine. ProxQP stops at 14 agents: one SQP solve
# of crossing-20 ran for more than 4 minutes (the time budget only retires a solver after a
# run ends). Machine, date, commit and compiler go
# into docs/benchmarks_machine.txt next to the numbers.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
PY=.venv/bin/python
SOLVERS=${SOLVERS:-turbo,hotstart,osqp,proxqp,piqp,hpipm,qpoases}
{
  echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores"
  echo "compiler: $(${CXX:-c++} --version | head -1); build type Release (-O3, no -march)"
  echo "solvers: $SOLVERS"
} > docs/benchmarks_machine.txt
cat docs/benchmarks_machine.txt
"$B/bench/bench_compare" --agents 2,4,6,10,14,20 --seeds 20 --threads-list 1,2 --time-budget-s 20 \
  --solvers "$SOLVERS" --max-agents proxqp=14,qpoases=6 --csv docs/benchmarks.csv
"$B/bench/bench_ablation" --agents 2,4,6,10,14 --repeats 3 --base-repeats 1 --csv docs/ablation.csv 2>/dev/null
"$B/apps/turboadmm" scenario -n 14 --out docs/crossing14.json
"$B/apps/turboadmm" solve -s docs/crossing14.json --json docs/crossing14_turbo.json --quiet
$PY scripts/bench_report.py docs/benchmarks.csv --out docs --ablation docs/ablation.csv
$PY scripts/plot_trajectories.py docs/crossing14.json docs/crossing14_turbo.json docs/crossing14_trajectories.png
echo "bench.sh: tables in docs/benchmarks_tables.md, figures docs/*.png"
