#!/usr/bin/env bash
# ThreadSanitizer run of the ADMM tests. GCC's libgomp is not TSan-aware (its barriers look
# like races), so this build uses clang with LLVM's libomp and the Archer OMPT tool, which
# tells TSan about OpenMP's synchronization.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build-tsan
ARCHER=$(clang++ -print-resource-dir | sed 's|/lib/clang/.*||')/lib/libarcher.so
[ -f "$ARCHER" ] || ARCHER=/usr/lib/llvm-14/lib/libarcher.so
[ -f "$ARCHER" ] || { echo "tsan.sh: libarcher.so not found (Debian package libomp-dev)" >&2; exit 1; }
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DTURBOADMM_SANITIZE=thread \
  -DTURBOADMM_BUILD_APPS=OFF -DTURBOADMM_BUILD_BENCH=OFF $(scripts/deps-prefix.sh) >/dev/null
cmake --build "$BUILD" -j 2 --target test_admm test_nonconvex_admm test_iteration_team test_observer
# The tests that run 2 threads, and enough of the rest to cover every code path of the loop.
# ignore_noninstrumented_modules: as Archer asks, so that libomp's own internals (and qpOASES,
# also not instrumented) are not reported; every access made by our code is still checked.
export OMP_TOOL_LIBRARIES="$ARCHER" TSAN_OPTIONS="halt_on_error=1 exitcode=66 ignore_noninstrumented_modules=1"
"$BUILD/tests/test_admm" --gtest_filter='AdmmThreads.*:AdmmFailures.*:AdmmCarryOver.*'
"$BUILD/tests/test_nonconvex_admm" --gtest_filter='NonconvexAdmmThreads.*'
# An observer that throws inside the 2-thread team: caught there, rethrown after the loop.
"$BUILD/tests/test_observer" --gtest_filter='Observer.AnExceptionItThrowsReachesTheCallerAndTheSolverStaysUsable'
# The team's timing tests (a balanced team stays, a crowded one goes solo) judge wall-clock
# behaviour, which ThreadSanitizer's slowdown distorts; the normal and ASan builds run them.
"$BUILD/tests/test_iteration_team" --gtest_filter='-IterationTeam.ABalancedTeamStaysATeam:IterationTeam.AnotherTaskOnTheTeamsCoresMakesItGoSolo' 
echo "tsan.sh: ThreadSanitizer found no race"
