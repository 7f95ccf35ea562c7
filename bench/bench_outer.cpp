// The two outer loops of the ADMM solvers on crossing-N (docs/design.md §5): the paper's SQP
// loop (one ADMM solve per convexified QP) and the ADMM loop (one ADMM run re-linearizing every
// K iterations, Anderson-accelerated). Loops and thread counts interleaved within each seed;
// every run recorded; a run counts as solved only if its trajectory passes the problem's
// checks recomputed here (separation, dynamics, boxes); failures are never timed.
//   bench_outer --agents 6,14,20,30 --seeds 20 --threads-list 1,2 --csv docs/outer_loop.csv
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "bench_stats.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;
using bench::median;

namespace {

struct Run {
  Status status = Status::Unsolved;
  bool verified = false;
  int outer_iterations = 0;
  long admm_iterations = 0, qp_iterations = 0;
  int relinearizations = 0, anderson_rejections = 0;
  double objective = 0.0, min_separation = 0.0, time_s = 0.0;
};

Run run_once(const Problem& p, OuterLoop outer, int threads, const std::string& solver, double pair_leave) {
  AdmmSettings admm = dynamic_cast<const AdmmBackend&>(*make_backend(solver)).settings();
  admm.threads = threads;
  SqpSettings settings;
  settings.outer = outer;
  settings.admm_loop.pair_leave_distance = pair_leave;
  Solver s(std::make_unique<AdmmBackend>(admm), settings);
  s.setup(p);
  const SqpResult r = s.solve();
  Run run;
  run.status = r.status;
  run.verified = bench::passes_checks(p, r);
  run.outer_iterations = r.iterations;
  const SqpTotals totals = iteration_totals(r);
  run.admm_iterations = totals.qp_iterations;
  run.qp_iterations = totals.inner_iterations;
  if (const AdmmInfo* info = s.admm_loop_info()) {
    run.relinearizations = info->relinearizations;
    run.anderson_rejections = info->anderson_rejections;
  }
  run.objective = r.objective;
  run.min_separation = r.min_separation.distance;
  run.time_s = r.solve_time_s;
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The SQP loop against the re-linearizing ADMM loop, on crossing-N"};
  std::vector<int> agents{6, 14, 20};
  std::vector<int> threads_list{1};
  std::vector<std::string> loops{"admm", "sqp"};
  std::string solver = "turbo", csv_path;
  int seeds = 20;
  double pair_leave = SqpSettings{}.admm_loop.pair_leave_distance;
  app.add_option("--agents", agents, "crossing-N sizes")->delimiter(',');
  app.add_option("--pair-leave", pair_leave,
                 "ADMM loop: pair copies leave the consensus beyond d + this × d_safe (inf: every copy always)");
  app.add_option("--seeds", seeds, "runs k = 0..seeds-1 (seed = k)");
  app.add_option("--threads-list", threads_list, "ADMM thread counts")->delimiter(',');
  app.add_option("--loops", loops, "outer loops: admm,sqp")->delimiter(',');
  app.add_option("--solver", solver, "ADMM solver spec (turbo, hotstart, base, with keys)");
  app.add_option("--csv", csv_path, "write one row per run");
  CLI11_PARSE(app, argc, argv);

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scenario,seed,outer,threads,solver,status,verified,outer_iterations,admm_iterations,qp_iterations,"
           "relinearizations,anderson_rejections,objective,min_separation,time_s\n";
  }
  using Key = std::tuple<int, std::string, int>;  // N, loop, threads
  std::map<Key, std::vector<Run>> runs;
  for (int n : agents)
    for (int seed = 0; seed < seeds; ++seed) {
      const Problem p = make_crossing(n, static_cast<std::uint64_t>(seed));
      for (const std::string& loop : loops)
        for (int threads : threads_list) {
          const Run r = run_once(p, outer_loop_from_string(loop), threads, solver, pair_leave);
          runs[{n, loop, threads}].push_back(r);
          if (csv.is_open())
            csv << "crossing-" << n << ',' << seed << ',' << loop << ',' << threads << ',' << solver << ','
                << to_string(r.status) << ',' << r.verified << ',' << r.outer_iterations << ',' << r.admm_iterations
                << ',' << r.qp_iterations << ',' << r.relinearizations << ',' << r.anderson_rejections << ','
                << r.objective << ',' << r.min_separation << ',' << r.time_s << '\n';
        }
    }
  // The settings every run used, from the library (the docs' scripts copy this line, so it
  // cannot go stale when a default changes).
  const AdmmSettings admm = dynamic_cast<const AdmmBackend&>(*make_backend(solver)).settings();
  const SqpSettings sqp;
  std::printf("settings: %s: rho %g, alpha %g, eps_abs %g; ADMM loop K = %d, Anderson memory %d, elastic mu %g, "
              "pair copies leave beyond d + %g d_safe and rejoin within d + %g d_safe\n\n",
              solver.c_str(), admm.rho, admm.over_relaxation, admm.eps_abs, sqp.admm_loop.relinearize_every,
              sqp.admm_loop.anderson_memory, sqp.elastic_weight, pair_leave, sqp.admm_loop.pair_join_distance);
  std::printf("| N | outer | threads | solved | ADMM iterations median (max) | time ms median | objective median |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto& [key, list] : runs) {
    std::vector<double> its, times, objectives;
    long max_its = 0;
    int solved = 0;
    for (const Run& r : list) {
      if (!r.verified) continue;
      ++solved;
      its.push_back(static_cast<double>(r.admm_iterations));
      max_its = std::max(max_its, r.admm_iterations);
      times.push_back(1e3 * r.time_s);
      objectives.push_back(r.objective);
    }
    std::printf("| %d | %s | %d | %d/%zu | %.0f (%ld) | %.1f | %.3f |\n", std::get<0>(key), std::get<1>(key).c_str(),
                std::get<2>(key), solved, list.size(), median(its), max_its, median(times), median(objectives));
  }
  return 0;
}
