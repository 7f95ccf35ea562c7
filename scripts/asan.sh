#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer leg: the whole ctest suite (every GoogleTest
# suite, the CLI test, the install-consumer test) built with clang (-O1 -g, asserts on) and
# LLVM's libomp. UBSan is fatal, leaks are detected, and every report goes to a log file as
# well: a report from a program whose failure a test expects (the CLI's bad-input checks)
# still fails this script. The solver libraries from the wheels are not instrumented.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build-asan
LOGS="$PWD/$BUILD/sanitizer-logs"
SUPPRESSIONS="$PWD/scripts/sanitizers"

configure_and_build() {
  cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_CXX_FLAGS="-fno-sanitize-recover=all" \
    -DTURBOADMM_SANITIZE=address,undefined -DTURBOADMM_BUILD_BENCH=OFF $(scripts/deps-prefix.sh) >/dev/null
  cmake --build "$BUILD" -j 2
}

export_sanitizer_options() {
  export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:strict_string_checks=1:log_path=$LOGS/report:log_exe_name=1"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:report_error_type=1:suppressions=$SUPPRESSIONS/ubsan.supp:log_path=$LOGS/report:log_exe_name=1"
  export LSAN_OPTIONS="suppressions=$SUPPRESSIONS/lsan.supp:print_suppressions=0"
}

# Prints every report and fails if there is one, whatever the exit codes said.
check_logs() {
  shopt -s nullglob
  local reports=("$LOGS"/*)
  if [ ${#reports[@]} -gt 0 ]; then
    for report in "${reports[@]}"; do echo "=== $report" >&2; cat "$report" >&2; done
    echo "asan.sh: ${#reports[@]} sanitizer report(s), see above" >&2
    return 1
  fi
}

rm -rf "$LOGS" && mkdir -p "$LOGS"
export_sanitizer_options  # the build runs the test programs too (gtest test discovery)
configure_and_build
status=0
ctest --test-dir "$BUILD" --output-on-failure -j 2 || status=$?
check_logs || status=1
[ $status -eq 0 ] && echo "asan.sh: AddressSanitizer and UndefinedBehaviorSanitizer found nothing"
exit $status
