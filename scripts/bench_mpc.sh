#!/usr/bin/env bash
# docs/mpc.md: closed-loop MPC (bench_mpc) on crossing-N and the random families, turbo (1 and 2
# threads) against OSQP in the same SQP-loop role, interleaved per seed; then the disturbed runs
# (state noise, input-gain mismatch, safety margin, the real-time iteration's ADMM budget). Both
# on a quiet machine and with one core kept busy by another process (BENCHMARKS.md); the
# before/after of the warm start's free-tail re-plan, and OMP_WAIT_POLICY=active. About 40 min
# on the 2-core reference machine. `make bench-mpc`; BENCH_MPC_SEEDS=… for fewer seeds.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
OUT=${OUT:-docs}
SEEDS=${BENCH_MPC_SEEDS:-20}
OSQP_SEEDS=${BENCH_MPC_OSQP_SEEDS:-5}   # OSQP's crossing-14 runs take 15 s to minutes
DISTURBED_RUNS=${BENCH_MPC_DISTURBED_RUNS:-100}
BENCH="$B/bench/bench_mpc"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
DISTURBED="--disturbance 0.02 --model-mismatch 0.05 --safety-margin 0.2"
SUBSAMPLED="--disturbance 0.02 --model-mismatch 0.05 --safety-margin 0.1 --between-samples"

runs() {  # $1: condition (quiet / busy)
  local c=$1
  "$BENCH" --scenarios crossing-6,crossing-14,crossing-20,crossing-30,swap-8,corridor-8,grid-9,random3d-8 \
    --solvers turbo:threads=1,turbo:threads=2 --seeds "$SEEDS" --csv "$OUT/mpc_turbo_$c.csv" > "$TMP/turbo_$c"
  "$BENCH" --scenarios crossing-6,crossing-14 --solvers turbo:threads=1,osqp --seeds "$OSQP_SEEDS" \
    --csv "$OUT/mpc_osqp_$c.csv" > "$TMP/osqp_$c"
  "$BENCH" --scenarios crossing-14 --solvers turbo:threads=2 --seeds "$DISTURBED_RUNS" $DISTURBED \
    --csv "$OUT/mpc_disturbed_$c.csv" > "$TMP/disturbed_$c"
  "$BENCH" --scenarios crossing-14 --solvers turbo:threads=2 --seeds "$DISTURBED_RUNS" $DISTURBED --admm-budget 30 \
    --csv "$OUT/mpc_rti_$c.csv" > "$TMP/rti_$c"
  "$BENCH" --scenarios crossing-14 --solvers turbo:threads=2 --seeds "$DISTURBED_RUNS" $SUBSAMPLED --admm-budget 30 \
    --csv "$OUT/mpc_subsampled_$c.csv" > "$TMP/subsampled_$c"
  "$BENCH" --scenarios crossing-6,crossing-14 --solvers turbo:threads=1,turbo:threads=2 --seeds "$SEEDS" \
    --between-samples --csv "$OUT/mpc_between_$c.csv" > "$TMP/between_$c"
}

quiet_load=$(cut -d' ' -f1-3 /proc/loadavg)
runs quiet
# The warm start's free-tail re-plan off (the previous default), for the before/after.
"$BENCH" --scenarios crossing-6,crossing-14,crossing-20 --solvers turbo:threads=1,turbo:threads=2 --seeds "$SEEDS" \
  --no-tail-replan --csv "$OUT/mpc_noreplan_quiet.csv" > "$TMP/noreplan_quiet"
# libgomp's idle threads spinning instead of sleeping between control steps (a deployment setting:
# OpenMP reads it at start-up only).
OMP_WAIT_POLICY=active "$BENCH" --scenarios crossing-6,crossing-14,crossing-20,crossing-30 \
  --solvers turbo:threads=1,turbo:threads=2 --seeds "$SEEDS" --csv "$OUT/mpc_active_quiet.csv" > "$TMP/active_quiet"
# crossing-50: one run of 3 steps (its cold solve does not converge: see docs/mpc.md), quiet only.
"$BENCH" --scenarios crossing-50 --solvers turbo:threads=2 --seeds 1 --steps 3 > "$TMP/c50"
sh -c 'while :; do :; done' &
busy=$!
trap 'kill $busy 2>/dev/null || true; rm -rf "$TMP"' EXIT
sleep 2
busy_load=$(cut -d' ' -f1-3 /proc/loadavg)
busy_running=$(awk '/^procs_running/ {print $2}' /proc/stat)
runs busy
OMP_WAIT_POLICY=active "$BENCH" --scenarios crossing-14 --solvers turbo:threads=1,turbo:threads=2 --seeds "$SEEDS" \
  --csv "$OUT/mpc_active_busy.csv" > "$TMP/active_busy"
kill $busy

section() {  # $1: title, $2: file
  echo "$1"
  echo
  echo '```'
  head -n 1 "$2"
  echo '```'
  echo
  tail -n +3 "$2"
  echo
}
{
  echo "# Closed-loop MPC: measured figures"
  echo
  echo "Regenerate: \`make bench-mpc\` (scripts/bench_mpc.sh, program bench/bench_mpc.cpp; one CSV row per run:"
  echo "docs/mpc_{turbo,osqp,disturbed,rti,subsampled,between,active}_{quiet,busy}.csv, docs/mpc_noreplan_quiet.csv). What the columns mean and what the figures say:"
  echo "docs/mpc-guide.md. Warm steps are the steps after the first, cold solve (which plans before the agents"
  echo "move and is reported apart); their times are pooled over the runs (p99 over all warm steps)."
  echo "A step that fell back is counted, never timed as a success."
  echo
  echo '```'
  scripts/machine_info.sh
  echo "load average (1/5/15 min) at the quiet runs' start: $quiet_load; at the busy runs' start: $busy_load (runnable tasks then: $busy_running)"
  echo '```'
  echo
  echo "## Quiet machine"
  echo
  section "### Undisturbed closed loop, turbo (1 and 2 threads)" "$TMP/turbo_quiet"
  section "### turbo against OSQP (one thread each; OSQP in the SQP loop, warm-started from the shifted plan)" "$TMP/osqp_quiet"
  section "### Disturbed: state noise, input-gain mismatch, safety margin ($DISTURBED_RUNS runs)" "$TMP/disturbed_quiet"
  section "### Disturbed, the real-time iteration (30 ADMM iterations per warm step)" "$TMP/rti_quiet"
  section "### Disturbed, sub-sample constraints and the real-time iteration ($DISTURBED_RUNS runs)" "$TMP/subsampled_quiet"
  section "### Undisturbed, sub-sample constraints" "$TMP/between_quiet"
  section "### Undisturbed, OMP_WAIT_POLICY=active (OpenMP's idle threads spin between control steps)" "$TMP/active_quiet"
  section "### Undisturbed, the warm start without the free-tail re-plan (MpcSettings::replan_tails off: the shifted plan as it is)" "$TMP/noreplan_quiet"
  section "### crossing-50 (one run, 3 steps)" "$TMP/c50"
  echo "## One core busy"
  echo
  section "### Undisturbed closed loop, turbo (1 and 2 threads)" "$TMP/turbo_busy"
  section "### turbo against OSQP" "$TMP/osqp_busy"
  section "### Disturbed ($DISTURBED_RUNS runs)" "$TMP/disturbed_busy"
  section "### Disturbed, the real-time iteration" "$TMP/rti_busy"
  section "### Disturbed, sub-sample constraints and the real-time iteration" "$TMP/subsampled_busy"
  section "### Undisturbed, sub-sample constraints" "$TMP/between_busy"
  section "### Undisturbed, OMP_WAIT_POLICY=active" "$TMP/active_busy"
} > "$OUT/mpc.md"
echo "bench_mpc.sh: $OUT/mpc.md"
