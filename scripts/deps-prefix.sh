#!/usr/bin/env bash
# Prints the CMake arguments that point the build at the solver wheels in .venv.
set -euo pipefail
cd "$(dirname "$0")/.."
site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
echo "-DCMAKE_PREFIX_PATH=$site/cmeel.prefix -DTURBOADMM_CASADI_DIR=$site/casadi"
