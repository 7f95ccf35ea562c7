// One solve of a built-in scenario at a given size (docs/scale.md, scripts/bench_scale.sh): one
// process per run, so that its peak memory is the run's own. Prints one CSV row (with --header,
// the header first). A run counts as solved only if its trajectory passes the problem's checks
// recomputed here (bench::passes_checks: separation of every pair, dynamics, boxes).
//   bench_scale --family swaps --agents 100 --seed 0 --threads 2
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <string>

#include "bench_stats.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;

namespace {

constexpr const char* kHeader =
    "family,N,seed,threads,solver,status,verified,admm_iterations,outer_iterations,pairs,active_copies,"
    "unreachable_copies,objective,min_separation,min_clearance,terminal_error,generate_s,setup_s,solve_s,max_rss_mb";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double max_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"One solve of a built-in scenario at scale: one CSV row"};
  std::string family = "swaps", solver = "turbo";
  int agents = 100, threads = 2;
  std::uint64_t seed = 0;
  double time_limit = 600.0;
  bool header = false;
  app.add_option("--family", family, "built-in scenario family (default swaps)");
  app.add_option("--agents", agents, "N");
  app.add_option("--seed", seed, "scenario seed");
  app.add_option("--threads", threads, "ADMM threads");
  app.add_option("--solver", solver, "solver spec (an ADMM one: turbo, hotstart, base, with keys)");
  app.add_option("--time-limit", time_limit, "wall time of the solve, s (a run stopped there is not solved)");
  app.add_flag("--header", header, "print the CSV header first");
  CLI11_PARSE(app, argc, argv);

  const auto t0 = std::chrono::steady_clock::now();
  const Problem p = make_scenario(scenario_family_from_string(family), agents, seed);
  const double generate_s = seconds_since(t0);
  AdmmSettings admm = dynamic_cast<const AdmmBackend&>(*make_backend(solver)).settings();
  admm.threads = threads;
  SqpSettings settings;
  settings.time_limit_s = time_limit;
  Solver s(std::make_unique<AdmmBackend>(admm), settings);
  s.setup(p);
  const SqpResult r = s.solve();
  const AdmmInfo* info = s.admm_loop_info();
  if (header) std::printf("%s\n", kHeader);
  std::printf("%s,%d,%llu,%d,%s,%s,%d,%ld,%d,%zu,%ld,%ld,%.10g,%.6f,%.3g,%.4f,%.4f,%.4f,%.4f,%.1f\n", family.c_str(),
              agents, static_cast<unsigned long long>(seed), threads, solver.c_str(), to_string(r.status),
              bench::passes_checks(p, r) ? 1 : 0, iteration_totals(r).qp_iterations, r.iterations, p.pairs.size(),
              info ? info->active_copies : -1L, info ? info->unreachable_copies : -1L, r.objective,
              r.min_separation.distance, r.min_separation.clearance(), r.mean_terminal_error, generate_s,
              r.setup_time_s, r.solve_time_s, max_rss_mb());
  return 0;
}
