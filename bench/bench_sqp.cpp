// SQP end-to-end timing of the centralized backends on crossing-N (docs/design.md §7):
// solvers interleaved in one process, every run recorded, failures counted, never timed.
//   bench_sqp --agents 2,4,6,10,14 --seeds 1 --repeats 5 --csv out.csv
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>

#include "bench_stats.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;
using bench::median;

int main(int argc, char** argv) {
  CLI::App app{"SQP timing of the centralized backends"};
  std::vector<int> agents{2, 4, 6, 10, 14};
  std::vector<std::string> solvers = backend_names();
  int seeds = 1, repeats = 5;
  std::string csv_path;
  app.add_option("--agents", agents)->delimiter(',');
  app.add_option("--solvers", solvers)->delimiter(',');
  app.add_option("--seeds", seeds, "runs k = 0..seeds-1 (seed = k)");
  app.add_option("--repeats", repeats, "timed repetitions of each run");
  app.add_option("--csv", csv_path, "write one row per run");
  CLI11_PARSE(app, argc, argv);

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scenario,seed,solver,repeat,status,sqp_iterations,wall_time_s,objective,min_separation,"
           "mean_terminal_error,dynamics_residual\n";
  }
  std::printf("%-12s %-8s %8s %10s %10s %8s\n", "scenario", "solver", "runs", "failed", "median_ms", "sqp_it");
  for (int n : agents) {
    std::map<std::string, std::vector<double>> times, iters;
    std::map<std::string, int> failures;
    for (int seed = 0; seed < seeds; ++seed) {
      const Problem p = make_crossing(n, seed);
      for (int rep = 0; rep < repeats; ++rep)
        for (const auto& solver : solvers) {  // interleaved: drift hits every solver alike
          const SqpResult r = solve(p, solver);
          const bool ok = is_solved(r.status) && r.min_separation.clearance() >= -1e-6;
          if (ok) {
            times[solver].push_back(r.solve_time_s);
            iters[solver].push_back(r.iterations);
          } else {
            ++failures[solver];
          }
          if (csv)
            csv << "crossing-" << n << ',' << seed << ',' << solver << ',' << rep << ',' << to_string(r.status) << ','
                << r.iterations << ',' << r.solve_time_s << ',' << r.objective << ',' << r.min_separation.distance
                << ',' << r.mean_terminal_error << ',' << r.dynamics_residual << '\n';
        }
    }
    for (const auto& solver : solvers)
      std::printf("crossing-%-3d %-8s %8d %10d %10.2f %8.1f\n", n, solver.c_str(), seeds * repeats,
                  failures[solver], 1e3 * median(times[solver]), median(iters[solver]));
    std::fflush(stdout);
  }
  return 0;
}
