// End-to-end speed of the default TurboADMM backend on crossing-N over many seeds
// (BENCHMARKS.md): thread counts interleaved per seed, every run recorded, failures
// counted, never timed.
//   bench_turbo --agents 14 --seeds 20 --threads-list 1,2 --csv docs/turbo_speed.csv
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>
#include <vector>

#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double mean(const std::vector<double>& v) {
  return v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}
double stddev(const std::vector<double>& v) {  // sample standard deviation
  if (v.size() < 2) return NAN;
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"End-to-end SQP time of the default TurboADMM backend, 1 vs more threads"};
  int agents = 14, seeds = 20;
  std::vector<int> threads_list{1, 2};
  bool paper_rho = false;
  std::string csv_path;
  app.add_option("--agents", agents, "crossing-N size");
  app.add_option("--seeds", seeds, "runs k = 0..seeds-1 (seed = k)");
  app.add_option("--threads-list", threads_list, "ADMM thread counts, interleaved per seed")->delimiter(',');
  app.add_flag("--paper-rho", paper_rho, "rho = 12.5, over_relaxation = 1.0");
  app.add_option("--csv", csv_path, "write one row per run");
  CLI11_PARSE(app, argc, argv);

  AdmmSettings defaults;  // variant turbo, riccati_shortcut, rho 5, alpha 1.6
  if (paper_rho) {
    defaults.rho = 12.5;
    defaults.over_relaxation = 1.0;
  }
  std::printf("# crossing-%d, seeds 0..%d, variant %s (riccati_shortcut %d), rho %g, alpha %g, eps_abs %g\n", agents,
              seeds - 1, to_string(defaults.variant), defaults.riccati_shortcut ? 1 : 0, defaults.rho,
              defaults.over_relaxation, defaults.eps_abs);

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scenario,seed,variant,threads,rho,alpha,status,sqp_iterations,admm_iterations,qp_iterations,"
           "hotstart_fallbacks,solve_time_ms,setup_time_ms,qp_time_ms,us_per_admm_iteration,objective,"
           "min_separation,mean_terminal_error\n";
  }

  struct Stats {
    std::vector<double> time_ms, setup_ms, qp_ms, us_per_it, sqp_its, admm_its, qp_its;
    int runs = 0, failed = 0;
  };
  std::map<int, Stats> stats;

  for (int seed = 0; seed < seeds; ++seed) {
    const Problem p = make_crossing(agents, seed);
    for (int threads : threads_list) {  // interleaved: drift hits every thread count alike
      AdmmSettings s = defaults;
      s.threads = threads;
      SqpSolver solver(std::make_unique<AdmmBackend>(s));
      solver.setup(p);
      const SqpResult r = solver.solve();
      long admm_its = 0, qp_its = 0, fallbacks = 0;
      double qp_wall = 0.0;
      for (const auto& h : r.history) {
        admm_its += h.qp.iterations;
        qp_its += h.qp.inner_iterations;
        fallbacks += h.qp.hotstart_fallbacks;
        qp_wall += h.qp_wall_time_s;
      }
      const double us_per_it = admm_its > 0 ? 1e6 * qp_wall / static_cast<double>(admm_its) : NAN;
      const bool ok = is_solved(r.status) && r.min_separation.distance >= p.d_safe - 1e-6;
      Stats& st = stats[threads];
      ++st.runs;
      if (ok) {
        st.time_ms.push_back(1e3 * r.solve_time_s);
        st.setup_ms.push_back(1e3 * r.setup_time_s);
        st.qp_ms.push_back(1e3 * qp_wall);
        st.us_per_it.push_back(us_per_it);
        st.sqp_its.push_back(r.iterations);
        st.admm_its.push_back(static_cast<double>(admm_its));
        st.qp_its.push_back(static_cast<double>(qp_its));
      } else {
        ++st.failed;
      }
      std::fprintf(stderr, "seed %2d threads %d %-14s sqp %3d admm %6ld qp %7ld fb %ld %9.1f ms %6.2f us/it\n", seed,
                   threads, to_string(r.status), r.iterations, admm_its, qp_its, fallbacks, 1e3 * r.solve_time_s,
                   us_per_it);
      if (csv) {
        csv << "crossing-" << agents << ',' << seed << ',' << to_string(s.variant) << ',' << threads << ',' << s.rho
            << ',' << s.over_relaxation << ',' << to_string(r.status) << ',' << r.iterations << ',' << admm_its << ','
            << qp_its << ',' << fallbacks << ',' << 1e3 * r.solve_time_s << ',' << 1e3 * r.setup_time_s << ','
            << 1e3 * qp_wall << ',' << us_per_it << ',' << r.objective << ',' << r.min_separation.distance << ','
            << r.mean_terminal_error << '\n';
        csv.flush();
      }
    }
  }

  std::printf("\n| threads | runs | failed | median ms | mean ± std ms | median setup ms | median QP ms | "
              "median SQP its | median ADMM its | median qpOASES its | median µs / ADMM it |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int threads : threads_list) {
    const Stats& st = stats[threads];
    std::printf("| %d | %d | %d | %.1f | %.1f ± %.1f | %.2f | %.1f | %.0f | %.0f | %.0f | %.2f |\n", threads, st.runs,
                st.failed, median(st.time_ms), mean(st.time_ms), stddev(st.time_ms), median(st.setup_ms),
                median(st.qp_ms), median(st.sqp_its), median(st.admm_its), median(st.qp_its), median(st.us_per_it));
  }
  if (threads_list.size() > 1) {
    const double t0 = median(stats[threads_list.front()].time_ms);
    for (std::size_t i = 1; i < threads_list.size(); ++i)
      std::printf("median speed-up %d -> %d threads: %.2fx\n", threads_list.front(), threads_list[i],
                  t0 / median(stats[threads_list[i]].time_ms));
  }
  std::printf("Failed runs (not converged or not collision-free) are excluded from every timing column.\n");
  return 0;
}
