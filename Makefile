# The two commands of the README:
#   make demo   sets up, builds, and solves crossing-14, printing the summary
#   make test   sets up, builds, and runs every test (ctest, then pytest on the Python package)
#   make python installs the Python package into .venv (pip install --no-build-isolation .)
#   make demo-python  make python, then the same demo from Python (python -m turboadmm)
#   make install-check  pip install . into a brand-new venv (build isolation, from PyPI), then runs it
#   make bench  every benchmark figure (docs/benchmarks*.md, outer_loop.md, threads_busy.md, docs/*.png; ~45 min here)
#   make bench-mpc  closed-loop MPC, turbo vs OSQP, quiet and busy, disturbed runs (docs/mpc.md; ~15 min)
#   make bench-scale  turbo on swaps-N, N = 10 … 500, 1 and 2 threads, quiet and busy (docs/scale.md; ~10 min)
#   make bench-quick  2 sizes × 3 seeds × every solver: a smoke test (CI), checks, never times
#   make sweep  504 generated scenarios × turbo, osqp (+ hpipm, proxqp, piqp at N ≤ 8), checked in numpy,
#               with the stationarity gap (docs/sweep.csv, docs/sweep.md; ~40 min on 2 workers)
#   make sweep-quick  the CI version (~2 min): fails on a solved run failing the check, a false infeasible, a crash
#   make asan   AddressSanitizer + UBSan build (clang, build-asan/) of everything ctest runs, and ctest
#   make tsan   ThreadSanitizer build (clang + LLVM libomp + Archer) of the ADMM tests, run with 2 threads
#   make fuzz   libFuzzer targets of the readers (build-fuzz/), FUZZ_SECONDS each (default 60)
#   make fuzz-cli  FUZZ_CLI_RUNS random, mostly malformed argument lists through the CLI (default 1000)
BUILD ?= build
JOBS ?= 2

PYTHON := .venv/bin/python

FUZZ_SECONDS ?= 60

.PHONY: setup configure build python demo demo-python install-check test bench bench-mpc bench-scale bench-quick sweep sweep-quick asan tsan fuzz fuzz-cli clean

setup:
	@scripts/setup.sh

configure: setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $$(scripts/deps-prefix.sh) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

# Without build isolation, so that the build uses the solver wheels already in .venv;
# the CMake tree lives in build/python (scikit-build-core's build-dir), reused next time.
python: setup
	@CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) $(PYTHON) -m pip install -q --no-build-isolation --no-deps -C build-dir=build/python .

demo: build
	$(BUILD)/apps/turboadmm solve --agents 14

# The Python package is a second build of the core (build/python, ~75 s the first time).
demo-python: python
	$(PYTHON) -m turboadmm

install-check: setup
	@JOBS=$(JOBS) scripts/check_fresh_install.sh

test: build python
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)
	TURBOADMM_BUILD_DIR=$(abspath $(BUILD)) $(PYTHON) -m pytest tests/python -q

bench: build python
	@scripts/bench.sh

bench-mpc: build
	@scripts/bench_mpc.sh

bench-scale: build
	@scripts/bench_scale.sh

bench-quick: build
	@scripts/bench_quick.sh

# SWEEP_ARGS passes options through, e.g. make sweep SWEEP_ARGS="--outer sqp" (scripts/sweep.py --help).
SWEEP_WORKERS ?= 2
sweep: python
	@$(PYTHON) scripts/sweep.py --workers $(SWEEP_WORKERS) --out docs/sweep $(SWEEP_ARGS)

sweep-quick: python
	@$(PYTHON) scripts/sweep.py --quick --strict --workers $(SWEEP_WORKERS) --out $(BUILD)/sweep_quick $(SWEEP_ARGS)

asan: setup
	@scripts/asan.sh

tsan: setup
	@scripts/tsan.sh

fuzz: setup
	@FUZZ_SECONDS=$(FUZZ_SECONDS) scripts/fuzz.sh

FUZZ_CLI_RUNS ?= 1000
fuzz-cli: build
	@$(PYTHON) scripts/fuzz_cli.py $(BUILD)/apps/turboadmm --runs $(FUZZ_CLI_RUNS) --work $(BUILD)/fuzz_cli

clean:
	rm -rf $(BUILD) build-asan build-tsan build-fuzz
