# The two commands of the README:
#   make demo   sets up, builds, and solves crossing-14, printing the summary
#   make test   sets up, builds, and runs every test
#   make bench  every benchmark figure (docs/benchmarks*.md, docs/*.png; 15–30 min)
#   make bench-quick  2 sizes × 3 seeds × every solver: a smoke test (CI), checks, never times
#   make tsan   ThreadSanitizer build (clang + LLVM libomp + Archer) of the ADMM tests, run with 2 threads
BUILD ?= build
JOBS ?= 2

.PHONY: setup configure build demo test bench bench-quick tsan clean

setup:
	@scripts/setup.sh

configure: setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $$(scripts/deps-prefix.sh) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	$(BUILD)/apps/turboadmm solve --agents 14

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

bench: build
	@scripts/bench.sh

bench-quick: build
	@scripts/bench_quick.sh

tsan: setup
	@scripts/tsan.sh

clean:
	rm -rf $(BUILD) build-tsan
