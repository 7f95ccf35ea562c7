#!/usr/bin/env bash
# docs/threads_busy.md: the ADMM loop on crossing-14/20, 1 and 2 threads, on a quiet machine and
# with one core kept busy by another process (BENCHMARKS.md): what a robot's computer, which is
# never idle, does to the thread team. About 4 min on the 2-core reference machine. Run by
# scripts/bench.sh; BENCH_OUTER=path runs another build's bench_outer (before/after comparisons).
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
OUT=${OUT:-docs}
SEEDS=${SEEDS:-10}
BENCH_OUTER=${BENCH_OUTER:-$B/bench/bench_outer}
run() { "$BENCH_OUTER" --agents 14,20 --seeds "$SEEDS" --threads-list 1,2 --loops admm --csv "$OUT/threads_$1.csv"; }
quiet_load=$(cut -d' ' -f1-3 /proc/loadavg)
run quiet > "$OUT/threads_quiet.tmp"
# The other process: one shell spinning on a core for as long as the busy runs last.
sh -c 'while :; do :; done' &
busy=$!
trap 'kill $busy 2>/dev/null || true' EXIT
sleep 2
busy_load=$(cut -d' ' -f1-3 /proc/loadavg)
busy_running=$(awk '/^procs_running/ {print $2}' /proc/stat)  # the load average lags; this does not
run busy > "$OUT/threads_busy.tmp"
kill $busy
{
  echo "# Threads on a quiet and on a busy machine"
  echo
  echo "Regenerate: \`scripts/bench_busy.sh\` (part of \`make bench\`; CSVs docs/threads_quiet.csv, docs/threads_busy.csv)."
  echo "The ADMM loop (turbo's default) on crossing-14 and crossing-20, seeds 0..$((SEEDS-1)), 1 and 2 threads"
  echo "interleaved per seed; \"busy\": another process (a shell loop) keeps one of the cores busy."
  echo "A run counts as solved only if its trajectory passes the checks recomputed by the program."
  echo
  echo '```'
  scripts/machine_info.sh
  echo "load average (1/5/15 min) at the quiet runs' start: $quiet_load; at the busy runs' start: $busy_load (runnable tasks then: $busy_running)"
  head -n 1 "$OUT/threads_quiet.tmp"  # bench_outer's own settings line
  echo '```'
  echo
  echo "## Quiet"
  echo
  tail -n +3 "$OUT/threads_quiet.tmp"
  echo
  echo "## One core busy"
  echo
  tail -n +3 "$OUT/threads_busy.tmp"
} > "$OUT/threads_busy.md"
rm -f "$OUT"/threads_*.tmp
echo "bench_busy.sh: $OUT/threads_busy.md"
