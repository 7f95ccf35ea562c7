#!/usr/bin/env bash
# docs/scale.md: turbo at scale on the swaps family (random starts at constant density,
# neighbours trading places: constant work per agent), N = 10 … 500, one process per run
# (bench/bench_scale.cpp: its peak memory is the run's), 1 and 2 threads on a quiet machine,
# 2 threads with one core kept busy by another process (BENCHMARKS.md). Runs interleaved per
# seed. `make bench-scale`; BENCH_SCALE_SEEDS=… (default 5), BENCH_SCALE_AGENTS=10,20,… .
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
OUT=${OUT:-docs}
SEEDS=${BENCH_SCALE_SEEDS:-5}
AGENTS=${BENCH_SCALE_AGENTS:-10,20,50,100,200,500}
BENCH="$B/bench/bench_scale"
CSV="$OUT/scale.csv"
PYTHON=${PYTHON:-.venv/bin/python}

run_all() {  # $1: condition, $2: thread counts (comma separated)
  local condition=$1
  IFS=, read -r -a sizes <<< "$AGENTS"
  IFS=, read -r -a threads <<< "$2"
  for seed in $(seq 0 $((SEEDS - 1))); do
    for n in "${sizes[@]}"; do
      for t in "${threads[@]}"; do
        row=$("$BENCH" --family swaps --agents "$n" --seed "$seed" --threads "$t" --time-limit 300) ||
          row="swaps,$n,$seed,$t,turbo,crashed,0,,,,,,,,,,,,,"
        echo "$condition,$row" >> "$CSV"
      done
    done
  done
}

echo "condition,$("$BENCH" --header --agents 2 | head -n 1)" > "$CSV"
quiet_load=$(cut -d' ' -f1-3 /proc/loadavg)
run_all quiet 1,2
sh -c 'while :; do :; done' &
busy=$!
trap 'kill $busy 2>/dev/null || true' EXIT
sleep 2
busy_load=$(cut -d' ' -f1-3 /proc/loadavg)
run_all busy 2
kill $busy
"$PYTHON" scripts/scale_report.py "$CSV" --machine "$(scripts/machine_info.sh)" \
  --loads "quiet runs' start: $quiet_load; busy runs' start: $busy_load" > "$OUT/scale.md"
echo "wrote $CSV and $OUT/scale.md"
