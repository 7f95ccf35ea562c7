#!/usr/bin/env bash
# `pip install .` into a brand-new virtual environment, as a new user would: with build
# isolation (pip fetches pyproject's build requirements, the pinned solver wheels included,
# from PyPI into a temporary build environment that it deletes afterwards). Then, from another
# folder: the installed libraries' RPATHs must be $ORIGIN-relative and every solver library
# must resolve inside the new venv; `python -m turboadmm` (the demo) and a solve with every
# backend must work; MOSEK must say why it cannot run, before and after its wheel is added.
# Prints the elapsed time of each step. KEEP=1 keeps the temporary folder.
set -euo pipefail
source_dir=$(cd "$(dirname "$0")/.." && pwd)
python=${PYTHON:-python3}
work=$(mktemp -d "${TMPDIR:-/tmp}/turboadmm-fresh.XXXXXX")
[[ ${KEEP:-0} == 1 ]] && echo "install-check: keeping $work" || trap 'rm -rf "$work"' EXIT
# Nothing from the caller's environment may help the build or the imports.
unset PIP_NO_BUILD_ISOLATION PIP_NO_DEPS PYTHONPATH VIRTUAL_ENV TURBOADMM_MOSEK_LIBRARY
export CMAKE_BUILD_PARALLEL_LEVEL=${JOBS:-2}

milliseconds() { echo $(($(date +%s%N) / 1000000)); }
elapsed() { local ms=$(($(milliseconds) - $1)); printf '%d.%d' $((ms / 1000)) $((ms % 1000 / 100)); }
step() {  # step NAME LOG COMMAND…: runs it quietly, prints its time, shows the log if it fails
  local name=$1 log=$2 start
  shift 2
  start=$(milliseconds)
  if ! "$@" >"$log" 2>&1; then
    echo "install-check: FAILED: $name (last lines of $log):" >&2
    tail -n 40 "$log" >&2
    exit 1
  fi
  echo "install-check: $name: $(elapsed "$start") s"
}

venv=$work/venv
step "python -m venv ($("$python" --version 2>&1))" "$work/venv.log" "$python" -m venv "$venv"
step "pip install . (build isolation, -j$CMAKE_BUILD_PARALLEL_LEVEL)" "$work/install.log" \
  "$venv/bin/python" -m pip install "$source_dir"
grep -E '^Successfully installed' "$work/install.log" | sed 's/^/install-check:   /'

mkdir "$work/elsewhere"
cd "$work/elsewhere"  # the source tree's python/turboadmm is not importable from here
site=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["platlib"])')
package=$site/turboadmm

check_libraries() {  # RUNPATHs relative, and each solver library found in this venv
  local so entry resolved
  for so in "$package"/_core*.so "$package"/libturboadmm.so; do
    [[ -f $so ]] || { echo "missing $so"; return 1; }
    entry=$(readelf -d "$so" | sed -n 's/.*(\(RUNPATH\|RPATH\)).*\[\(.*\)\]/\2/p')
    echo "$(basename "$so"): RUNPATH $entry"
    if tr ':' '\n' <<<"$entry" | grep -qv '^\$ORIGIN'; then
      echo "absolute RPATH entry in $so"
      return 1
    fi
  done
  for lib in libturboadmm.so libosqp.so libhpipm.so libblasfeo.so libqpOASES.so; do
    resolved=$(ldd "$package"/_core*.so | awk -v lib="$lib" 'index($1, lib) == 1 {print $3}')
    echo "$lib => $resolved"
    if [[ $resolved != "$venv"/* ]]; then
      echo "$lib not resolved inside $venv"
      return 1
    fi
  done
}
step "RPATHs relative, solver libraries resolved in the venv" "$work/libraries.log" check_libraries
sed 's/^/install-check:   /' "$work/libraries.log"

step "python -m turboadmm (the demo, crossing-14)" "$work/demo.log" "$venv/bin/python" -m turboadmm
grep -E '^(status|SQP iterations|min separation)' "$work/demo.log" | sed 's/^/install-check:   /' || true

cat >"$work/solve_check.py" <<'EOF'
"""Every backend on crossing-4 from the installed package; MOSEK must say why it cannot run."""
import importlib.metadata
import sys
import time

import turboadmm

assert turboadmm.__file__.startswith(sys.prefix), turboadmm.__file__
assert turboadmm.__version__ == importlib.metadata.version("turboadmm"), turboadmm.__version__
problem = turboadmm.make_crossing(4, seed=1)
for backend in ["turbo", "osqp", "proxqp", "piqp", "hpipm", "qpoases"]:
    start = time.perf_counter()
    result = turboadmm.solve(problem, backend)
    separation = result.min_separation.distance
    print(f"{backend:8s} {result.status}  objective {result.objective:.6g}  min separation {separation:.4f}"
          f"  {time.perf_counter() - start:.2f} s")
    assert result.solved and separation >= problem.d_safe - 1e-6, backend
try:
    turboadmm.Solver("mosek").setup(problem)
    print("mosek    set up (a licence exists here)")
except turboadmm.SolverUnavailableError as error:
    print(f"mosek    unavailable: {error}")
    expected = sys.argv[1]  # "cannot load" without the wheel, "licence" with it
    assert expected in str(error), f"expected {expected!r}"
print(f"turboadmm {turboadmm.__version__} from {turboadmm.__file__}")
EOF
step "import and solve with every backend" "$work/solve.log" "$venv/bin/python" "$work/solve_check.py" "cannot load"
sed 's/^/install-check:   /' "$work/solve.log"

mosek_pin=$(sed -n 's/^mosek = \["\(.*\)"\]/\1/p' "$source_dir/pyproject.toml")
step "pip install $mosek_pin (the [mosek] extra)" "$work/mosek.log" "$venv/bin/python" -m pip install "$mosek_pin"
step "MOSEK found through the RUNPATH" "$work/mosek_solve.log" "$venv/bin/python" "$work/solve_check.py" "licence"
grep '^mosek' "$work/mosek_solve.log" | sed 's/^/install-check:   /'
echo "install-check: passed"
