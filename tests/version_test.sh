#!/usr/bin/env bash
# One version: CMakeLists.txt's project() line (read here as text) must equal what the installed
# package says — the CLI's --version, the CMake package version file, version.hpp.
set -euo pipefail
build_dir=$1 source_dir=$2 work=$3
rm -rf "$work"
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
expected=$(sed -n 's/^project(turboadmm VERSION \([0-9.]*\).*/\1/p' "$source_dir/CMakeLists.txt")
[[ $expected =~ ^[0-9]+\.[0-9]+\.[0-9]+$ ]] || { echo "no version in CMakeLists.txt: '$expected'"; exit 1; }

cli=$("$work/prefix/bin/turboadmm" --version)
config=$(find "$work/prefix" -name turboadmmConfigVersion.cmake)
echo 'include(${CONFIG})
message("${PACKAGE_VERSION}")' >"$work/print_version.cmake"
package=$(cmake -DCONFIG="$config" -P "$work/print_version.cmake" 2>&1)
header=$(sed -n 's/^#define TURBOADMM_VERSION "\(.*\)"/\1/p' "$work/prefix/include/turboadmm/version.hpp")

status=0
for pair in "cli:$cli" "cmake-package:$package" "version.hpp:$header"; do
  if [[ ${pair#*:} != "$expected" ]]; then
    echo "${pair%%:*} says '${pair#*:}', CMakeLists.txt says '$expected'"
    status=1
  fi
done
[[ $status == 0 ]] && echo "version $expected everywhere"
exit $status
