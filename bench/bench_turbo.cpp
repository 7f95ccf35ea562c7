// End-to-end speed of the default TurboADMM backend on crossing-N over many seeds
// (docs/design.md §7): thread counts interleaved per seed, every run recorded, failures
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

#include "bench_stats.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;
using bench::mean;
using bench::median;
using bench::stddev;

namespace {

// Forwards to an AdmmBackend and adds up its per-QP AdmmInfo (last_info() holds only the
// latest QP): the split of ADMM time into agent QPs, pair projections and residuals.
class Accumulating final : public QpBackend {
 public:
  explicit Accumulating(const AdmmSettings& s) : inner_(s) {}
  std::string name() const override { return inner_.name(); }
  void setup(const Problem& p) override { inner_.setup(p); }
  QpSolveResult solve(const Linearization& lin, const Trajectory& point) override {
    QpSolveResult r = inner_.solve(lin, point);
    const AdmmInfo& i = inner_.last_info();
    agent_s += i.agent_time_s;
    pair_s += i.pair_time_s;
    residual_s += i.residual_time_s;
    riccati += i.riccati_solutions;
    working_set += i.working_set_solutions;
    return r;
  }
  double agent_s = 0.0, pair_s = 0.0, residual_s = 0.0;
  long riccati = 0, working_set = 0;

 private:
  AdmmBackend inner_;
};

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

  AdmmSettings defaults;  // variant turbo, riccati_shortcut, rho 5, alpha 1.8
  if (paper_rho) {
    defaults.rho = 12.5;
    defaults.over_relaxation = 1.0;
  }
  std::printf("# crossing-%d, seeds 0..%d, variant %s (riccati_shortcut %d, working_set_reuse %d), rho %g, alpha %g, "
              "eps_abs %g\n",
              agents, seeds - 1, to_string(defaults.variant), defaults.riccati_shortcut ? 1 : 0,
              defaults.working_set_reuse ? 1 : 0, defaults.rho,
              defaults.over_relaxation, defaults.eps_abs);

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scenario,seed,variant,threads,rho,alpha,status,sqp_iterations,admm_iterations,qp_iterations,"
           "hotstart_fallbacks,solve_time_ms,setup_time_ms,qp_time_ms,us_per_admm_iteration,us_agent_qps,"
           "us_pairs,us_residuals,riccati_share,working_set_share,objective,"
           "min_separation,mean_terminal_error\n";
  }

  struct Stats {
    std::vector<double> time_ms, setup_ms, qp_ms, us_per_it, us_agent, us_pair, us_residual, riccati_share,
        working_set_share, sqp_its, admm_its, qp_its;
    int runs = 0, failed = 0;
  };
  std::map<int, Stats> stats;

  for (int seed = 0; seed < seeds; ++seed) {
    const Problem p = make_crossing(agents, seed);
    for (int threads : threads_list) {  // interleaved: drift hits every thread count alike
      AdmmSettings s = defaults;
      s.threads = threads;
      auto backend = std::make_unique<Accumulating>(s);
      const Accumulating& acc = *backend;
      SqpSolver solver(std::move(backend));
      solver.setup(p);
      const SqpResult r = solver.solve();
      const SqpTotals totals = iteration_totals(r);
      const long admm_its = totals.qp_iterations, qp_its = totals.inner_iterations,
                 fallbacks = totals.hotstart_fallbacks;
      const double qp_wall = totals.qp_wall_time_s;
      const double its = admm_its > 0 ? static_cast<double>(admm_its) : NAN;
      const double us_per_it = 1e6 * qp_wall / its;
      const double us_agent = 1e6 * acc.agent_s / its, us_pair = 1e6 * acc.pair_s / its,
                   us_residual = 1e6 * acc.residual_s / its;
      // Shares of the agent QPs answered without qpOASES.
      const double riccati_share = acc.riccati / (its * agents);
      const double working_set_share = acc.working_set / (its * agents);
      const bool ok = is_solved(r.status) && r.min_separation.distance >= p.d_safe - 1e-6;
      Stats& st = stats[threads];
      ++st.runs;
      if (ok) {
        st.time_ms.push_back(1e3 * r.solve_time_s);
        st.setup_ms.push_back(1e3 * r.setup_time_s);
        st.qp_ms.push_back(1e3 * qp_wall);
        st.us_per_it.push_back(us_per_it);
        st.us_agent.push_back(us_agent);
        st.us_pair.push_back(us_pair);
        st.us_residual.push_back(us_residual);
        st.riccati_share.push_back(riccati_share);
        st.working_set_share.push_back(working_set_share);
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
            << 1e3 * qp_wall << ',' << us_per_it << ',' << us_agent << ',' << us_pair << ',' << us_residual << ','
            << riccati_share << ',' << working_set_share << ',' << r.objective << ','
            << r.min_separation.distance << ',' << r.mean_terminal_error << '\n';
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
  std::printf("\nPer ADMM iteration (median over converged runs; agent QPs + pairs + residuals = ADMM solve "
              "time, the rest of µs / ADMM it is SQP-side assembly inside the backend call):\n");
  std::printf("| threads | µs agent QPs | µs pairs + duals | µs residuals | agent QPs by Riccati | "
              "by last working set |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|\n");
  for (int threads : threads_list) {
    const Stats& st = stats[threads];
    std::printf("| %d | %.2f | %.2f | %.2f | %.1f %% | %.1f %% |\n", threads, median(st.us_agent), median(st.us_pair),
                median(st.us_residual), 100.0 * median(st.riccati_share), 100.0 * median(st.working_set_share));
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
