#!/usr/bin/env bash
# libFuzzer runs of the readers: fuzz_scenario, fuzz_solver_spec, fuzz_qps (fuzz/), each for
# FUZZ_SECONDS (default 60) from its seed corpus in fuzz/corpus/<target>. The library is built
# with clang, -fsanitize=fuzzer-no-link,address,undefined, in build-fuzz/. Prints each
# target's run count; fails on any crash, leak, timeout or sanitizer report.
#   FUZZ_SECONDS=600 scripts/fuzz.sh fuzz_scenario   # one target, longer
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build-fuzz
SECONDS_PER_TARGET=${FUZZ_SECONDS:-60}
TARGETS=("$@")
((${#TARGETS[@]})) || TARGETS=(fuzz_scenario fuzz_solver_spec fuzz_qps)

cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DTURBOADMM_BUILD_FUZZ=ON \
  -DTURBOADMM_BUILD_TESTS=OFF -DTURBOADMM_BUILD_APPS=OFF -DTURBOADMM_BUILD_BENCH=OFF $(scripts/deps-prefix.sh) >/dev/null
cmake --build "$BUILD" -j 2 --target "${TARGETS[@]}"

# One OpenMP thread (the ADMM backends): the fuzzer measures one input at a time.
export OMP_NUM_THREADS=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for target in "${TARGETS[@]}"; do
  work=$BUILD/corpus/$target artifacts=$BUILD/artifacts/$target/
  mkdir -p "$work" "$artifacts"
  dict=()
  [ -f "fuzz/$target.dict" ] && dict=(-dict="fuzz/$target.dict")
  log=$BUILD/$target.log
  # New inputs go to the work corpus; the checked-in seeds are only read.
  if "$BUILD/fuzz/$target" "$work" "fuzz/corpus/$target" "${dict[@]}" -max_total_time="$SECONDS_PER_TARGET" \
      -max_len=8192 -timeout=20 -rss_limit_mb=4096 -artifact_prefix="$artifacts" -print_final_stats=1 \
      >"$log" 2>&1; then
    echo "fuzz.sh: $target: $(grep -o 'Done [0-9]* runs in [0-9]* second(s)' "$log" | tail -1)"
  else
    status=1
    echo "fuzz.sh: $target FAILED (log $log, inputs in $artifacts):" >&2
    grep -E "ERROR|SUMMARY|runtime error|fuzz_scenario:|Test unit written" "$log" | head -20 >&2
  fi
done
exit $status
