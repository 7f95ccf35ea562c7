#!/usr/bin/env bash
# docs/outer_loop.md: turbo's two outer loops on crossing-N, 20 seeds each (bench/bench_outer.cpp):
# the ADMM loop at every N from 2 to 30 on one thread, at N = 14/20/30 on two, and the paper's SQP
# loop at N = 14/20, and the ADMM loop with every pair copy always at N = 14/20/30. About 15 min on the 2-core reference machine. Run by scripts/bench.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${BUILD:-build}
OUT=${OUT:-docs}
SEEDS=${SEEDS:-20}
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
"$B/bench/bench_outer" --agents "$(seq -s, 2 30)" --seeds "$SEEDS" --threads-list 1 --loops admm \
  --csv "$OUT/outer_loop.csv" > "$OUT/outer_loop_admm1.tmp"
"$B/bench/bench_outer" --agents 14,20,30 --seeds "$SEEDS" --threads-list 2 --loops admm \
  --csv "$OUT/outer_loop_threads2.csv" > "$OUT/outer_loop_admm2.tmp"
"$B/bench/bench_outer" --agents 14,20 --seeds "$SEEDS" --threads-list 1 --loops sqp \
  --csv "$OUT/outer_loop_sqp.csv" > "$OUT/outer_loop_sqp.tmp"
"$B/bench/bench_outer" --agents 14,20,30 --seeds "$SEEDS" --threads-list 1,2 --loops admm --pair-leave inf \
  --csv "$OUT/outer_loop_every_copy.csv" > "$OUT/outer_loop_every_copy.tmp"
load_after=$(cut -d' ' -f1-3 /proc/loadavg)
{
  echo "# The two outer loops of turbo on crossing-N"
  echo
  echo "Regenerate: \`scripts/bench_outer.sh\` (part of \`make bench\`; CSVs: docs/outer_loop.csv, _threads2.csv, _sqp.csv)."
  echo "A run counts as solved only if its trajectory passes the checks recomputed by the program"
  echo "(separation ≥ d_safe − 1e-6, dynamics and boxes ≤ 1e-6); medians over the solved runs, $SEEDS seeds (0..$((SEEDS-1)))."
  echo "Iteration counts are deterministic; times are wall-clock, one run each."
  echo
  echo '```'
  scripts/machine_info.sh
  echo "load average (1/5/15 min) before: $load_before, after: $load_after"
  head -n 1 "$OUT/outer_loop_admm1.tmp"  # bench_outer's own settings line
  echo "outer = admm (the ADMM loop, turbo's default) or sqp (the paper's loop, elastic rows)"
  echo '```'
  echo
  echo "## ADMM loop, one thread, every N"
  echo
  tail -n +3 "$OUT/outer_loop_admm1.tmp"
  echo
  echo "## ADMM loop, two threads"
  echo
  tail -n +3 "$OUT/outer_loop_admm2.tmp"
  echo
  echo "## The paper's SQP loop over the same ADMM backend, one thread"
  echo
  tail -n +3 "$OUT/outer_loop_sqp.tmp"
  echo
  echo "## The ADMM loop with every pair copy always in the consensus (before the active copies)"
  echo
  echo "\`--pair-leave inf\` (AdmmLoopSettings::pair_leave_distance = inf; docs/design.md §2.3)."
  echo
  tail -n +3 "$OUT/outer_loop_every_copy.tmp"
} > "$OUT/outer_loop.md"
rm -f "$OUT"/outer_loop_*.tmp
echo "bench_outer.sh: $OUT/outer_loop.md"
