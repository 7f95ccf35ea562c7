#!/usr/bin/env bash
# make bench: every figure of docs/benchmarks.md and docs/ablation.md, from a built tree.
# About 60 min on the 2-core reference machine (bench_compare ~30, ablation ~3, bench_outer ~12, bench_busy ~3, bench_nlp ~15). ProxQP stops at 14 agents: one SQP solve
# of crossing-20 ran for more than 4 minutes (the time budget only retires a solver after a
# run ends); dense qpOASES at 4 (one crossing-6 solve takes 15 s, 500× TurboADMM); the extra
# HPIPM modes at 14. Machine, date, commit and compiler go
# into docs/benchmarks_machine.txt next to the numbers.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
PY=.venv/bin/python
# osqp: tight (1e-6, polished); osqp:…: ADMM's tolerance with the same kind of collision margin
# (docs/osqp_tuning.md). HPIPM in its three relevant modes; mosek runs only with a licence.
OSQP_LOOSE=osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4
SOLVERS=${SOLVERS:-turbo,turbo@sqp,hotstart,osqp,$OSQP_LOOSE,proxqp,piqp,hpipm,hpipm:mode=speed_abs,hpipm:mode=robust,qpoases,mosek}
{
  scripts/machine_info.sh
  echo "solvers: $SOLVERS"
} > docs/benchmarks_machine.txt
cat docs/benchmarks_machine.txt
"$B/bench/bench_compare" --agents 2,4,6,10,14,20 --seeds 20 --threads-list 1,2 --time-budget-s 20 \
  --solvers "$SOLVERS" --max-agents proxqp=14,qpoases=4,hpipm:mode=speed_abs=14,hpipm:mode=robust=14 --csv docs/benchmarks.csv
"$B/bench/bench_ablation" --agents 2,4,6,10,14 --repeats 3 --base-repeats 1 --csv docs/ablation.csv 2>/dev/null
"$B/bench/hpipm_analysis" --agents 4 --csv docs/hpipm_analysis.csv > docs/hpipm_analysis_table.md
"$B/apps/turboadmm" scenario -n 14 --out docs/crossing14.json
"$B/apps/turboadmm" solve -s docs/crossing14.json --json docs/crossing14_turbo.json --quiet
$PY scripts/bench_report.py docs/benchmarks.csv --out docs --ablation docs/ablation.csv
$PY scripts/plot_trajectories.py docs/crossing14.json docs/crossing14_turbo.json docs/crossing14_trajectories.png
scripts/bench_outer.sh  # crossing-N 2..30, both outer loops, ~12 min
scripts/bench_busy.sh   # threads on a quiet and a busy machine, ~3 min
scripts/bench_turbo.sh  # one ADMM iteration by phase, crossing-6..30, quiet and busy, ~10 min
$PY scripts/bench_gap.py --agents 2,6,14 --seeds 5 --out docs/stationarity_gap.md  # IPOPT from turbo's point, ~1 min
$PY scripts/bench_nlp.py --agents 2,6,14 --seeds 5 --out docs/nlp_baselines  # IPOPT/FATROP from scratch, ~15 min
echo "bench.sh: tables in docs/benchmarks_tables.md, figures docs/*.png, gap in docs/stationarity_gap.md, NLP baselines in docs/nlp_baselines.md"
