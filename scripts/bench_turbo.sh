#!/usr/bin/env bash
# docs/turbo_iteration.md: the cost of one ADMM iteration of turbo's ADMM loop by phase, and the
# end-to-end crossing-N times, 1 and 2 threads, on a quiet machine and with one core kept busy
# by another process (BENCHMARKS.md). Part of `make bench` (~10 min at the defaults here).
# NATIVE=1 also builds the library with -march=native (build-native/, ~5 min) and runs the
# quiet part there: the portable and the native build side by side.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
OUT=${OUT:-docs}
SEEDS=${SEEDS:-20}
AGENTS=${AGENTS:-6,10,14,20,30}
BUSY_AGENTS=${BUSY_AGENTS:-14,20}
run() { "$1/bench/bench_turbo" --agents "$2" --seeds "$SEEDS" --threads-list 1,2 --csv "$OUT/turbo_iteration_$3.csv"; }
quiet_load=$(cut -d' ' -f1-3 /proc/loadavg)
run "$B" "$AGENTS" quiet > "$OUT/turbo_quiet.tmp"
sh -c 'while :; do :; done' &  # the other process: one shell spinning on a core
busy=$!
trap 'kill $busy 2>/dev/null || true' EXIT
sleep 2
busy_running=$(awk '/^procs_running/ {print $2}' /proc/stat)
run "$B" "$BUSY_AGENTS" busy > "$OUT/turbo_busy.tmp"
kill $busy
if [ "${NATIVE:-0}" = 1 ]; then
  cmake -S . -B build-native -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=-march=native $(scripts/deps-prefix.sh) >/dev/null
  cmake --build build-native -j "${JOBS:-2}" --target bench_turbo >/dev/null
  run build-native "$AGENTS" native > "$OUT/turbo_native.tmp"
fi
{
  echo "# One ADMM iteration by phase, and crossing-N end to end"
  echo
  echo "Regenerate: \`scripts/bench_turbo.sh\` (part of \`make bench\`; one row per run in docs/turbo_iteration_*.csv)."
  echo "turbo's default outer loop (the ADMM loop), default settings, crossing-N seeds 0..$((SEEDS-1)), 1 and 2 threads"
  echo "interleaved per seed. A run counts as solved only if its trajectory passes the checks recomputed by the"
  echo "program; failures are never timed. \"busy\": another process (a shell loop) keeps one of the two cores busy."
  echo
  echo '```'
  scripts/machine_info.sh
  echo "load average (1/5/15 min) at the quiet runs' start: $quiet_load; runnable tasks at the busy runs' start: $busy_running"
  head -n 1 "$OUT/turbo_quiet.tmp"
  echo '```'
  echo
  echo "## Quiet machine (portable build)"
  echo
  tail -n +3 "$OUT/turbo_quiet.tmp"
  echo
  echo "## One core busy (portable build)"
  echo
  tail -n +3 "$OUT/turbo_busy.tmp"
  if [ -f "$OUT/turbo_native.tmp" ]; then
    echo
    echo "## Quiet machine, library built with -march=native"
    echo
    tail -n +3 "$OUT/turbo_native.tmp"
  fi
} > "$OUT/turbo_iteration.md"
rm -f "$OUT"/turbo_*.tmp
echo "bench_turbo.sh: $OUT/turbo_iteration.md"
