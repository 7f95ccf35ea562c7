// The cost of one ADMM iteration of turbo's default outer loop (the ADMM loop, docs/design.md
// §5) on crossing-N, split by phase, and the end-to-end times (issue "an ADMM iteration at the
// machine's limit"). Thread counts interleaved within each seed; every run recorded; a run
// counts as solved only if its trajectory passes the problem's checks recomputed here
// (separation, dynamics, boxes); failures are never timed.
//   bench_turbo --agents 6,10,14,20,30 --seeds 20 --threads-list 1,2 --csv docs/turbo_iteration.csv
// Phases (AdmmInfo): agents = the agent updates up to the barrier after them (working-set maps,
// qpOASES, Hessian rebuilds after copy changes; with the preparation phase that writes
// Anderson's point back into the pairs); pairs = the pair steps up to the next barrier (with
// Anderson's gathers and partial sums); serial = the rest of the iteration on thread 0
// (residuals, Anderson's decision, period ends).
// The machine line measures what two threads can get here: the same compute kernel on 1
// thread, then on 2 at once (twice the work); 1.0× means two free cores, 2.0× one core's worth
// (a busy or oversubscribed host). It is taken before and after the runs.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <thread>
#include <cstdio>
#include <fstream>
#include <map>
#include <utility>
#include <vector>

#include "bench_stats.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;
using bench::median;

namespace {

// A small dense matrix-vector loop (the size of a crossing agent's map), ~50 ms on one thread.
double kernel_seconds() {
  const auto start = std::chrono::steady_clock::now();
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant(44, 40, 1e-3);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(40), y(44);
  double sink = 0.0;
  for (int r = 0; r < 200000; ++r) {
    y.noalias() = A * x;
    sink += y[r % 44];
    x[r % 40] += 1e-12;
  }
  volatile double keep = sink;
  (void)keep;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Two copies of the kernel at once over one copy alone, best of 3 (see the header).
double parallel_capacity() {
  double ratio = 1e300;
  for (int trial = 0; trial < 3; ++trial) {
    const double one = kernel_seconds();
    const auto start = std::chrono::steady_clock::now();
    std::thread other([] { kernel_seconds(); });
    kernel_seconds();
    other.join();
    const double two = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ratio = std::min(ratio, two / one);
  }
  return ratio;
}

struct Run {
  Status status = Status::Unsolved;
  bool verified = false;
  long iterations = 0, qp_iterations = 0, map_answers = 0, agent_updates = 0;
  int single_thread_from = 0;  // the team went on alone after this iteration (0: never)
  double time_ms = 0.0, us_agents = 0.0, us_pairs = 0.0, us_serial = 0.0, us_total = 0.0;
};

Run run_once(const Problem& p, int threads) {
  AdmmSettings admm;  // the defaults: turbo, rho 5, alpha 1.8, maps and their active-set steps
  admm.threads = threads;
  Solver s("turbo", admm, SqpSettings{});
  s.setup(p);
  const SqpResult r = s.solve();
  Run run;
  run.status = r.status;
  run.verified = bench::passes_checks(p, r);
  run.time_ms = 1e3 * r.solve_time_s;
  if (const AdmmInfo* info = s.admm_loop_info(); info != nullptr && info->iterations > 0) {
    const double k = info->iterations;
    run.iterations = info->iterations;
    run.qp_iterations = info->qp_iterations;
    run.map_answers = info->working_set_solutions;
    run.agent_updates = static_cast<long>(info->iterations) * p.num_agents();
    run.us_agents = 1e6 * info->agent_time_s / k;
    run.us_pairs = 1e6 * info->pair_time_s / k;
    run.us_serial = 1e6 * info->residual_time_s / k;
    run.us_total = 1e6 * info->total_time_s / k;
    run.single_thread_from = info->single_thread_from;
  }
  return run;
}

const char* build_flags() {
#if defined(__AVX512F__)
  return "AVX-512";
#elif defined(__AVX2__) && defined(__FMA__)
  return "AVX2+FMA";
#elif defined(__AVX__)
  return "AVX";
#else
  return "portable x86-64 (SSE2, no FMA)";
#endif
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Cost per ADMM iteration of turbo's ADMM loop by phase, and end-to-end times, on crossing-N"};
  std::vector<int> agents{6, 10, 14, 20, 30}, threads_list{1, 2};
  int seeds = 20;
  std::string csv_path;
  app.add_option("--agents", agents, "crossing-N sizes")->delimiter(',');
  app.add_option("--seeds", seeds, "seeds 0..seeds-1 per size");
  app.add_option("--threads-list", threads_list, "thread counts, interleaved per seed")->delimiter(',');
  app.add_option("--csv", csv_path, "one row per run");
  CLI11_PARSE(app, argc, argv);

  std::printf("# turbo, ADMM loop, default settings; bench program built with %s; library flags in the machine "
              "lines; seeds 0..%d\n",
              build_flags(), seeds - 1);
  const double capacity_before = parallel_capacity();
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scenario,seed,threads,status,verified,admm_iterations,qp_iterations,map_answer_share,solve_time_ms,"
           "us_agents,us_pairs,us_serial,us_per_iteration,single_thread_from\n";
  }
  std::map<std::pair<int, int>, std::vector<Run>> runs;
  for (int n : agents)
    for (int seed = 0; seed < seeds; ++seed) {
      const Problem p = make_crossing(n, seed);
      for (int threads : threads_list) {
        const Run r = run_once(p, threads);
        runs[{n, threads}].push_back(r);
        std::fprintf(stderr, "crossing-%d seed %2d threads %d %-14s %s its %6ld qp its %6ld %8.1f ms %7.1f us/it\n", n,
                     seed, threads, to_string(r.status), r.verified ? "ok " : "BAD", r.iterations, r.qp_iterations,
                     r.time_ms, r.us_total);
        if (csv)
          csv << "crossing-" << n << ',' << seed << ',' << threads << ',' << to_string(r.status) << ','
              << (r.verified ? 1 : 0) << ',' << r.iterations << ',' << r.qp_iterations << ','
              << (r.agent_updates > 0 ? static_cast<double>(r.map_answers) / r.agent_updates : NAN) << ','
              << r.time_ms << ',' << r.us_agents << ',' << r.us_pairs << ',' << r.us_serial << ',' << r.us_total
              << ',' << r.single_thread_from << '\n';
      }
    }

  std::printf("\n| N | threads | solved | median ADMM its | median ms | µs/it agents | µs/it pairs | µs/it serial | "
              "µs/it total | qpOASES its / it | agent QPs by the maps | runs gone single-thread |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  std::map<int, double> median_ms;  // threads_list.front(), per N
  for (int n : agents)
    for (int threads : threads_list) {
      std::vector<double> its, ms, ag, pa, se, to, qp, maps;
      int solved = 0, solo = 0;
      const std::vector<Run>& rs = runs[{n, threads}];
      for (const Run& r : rs) {
        solo += r.single_thread_from > 0 ? 1 : 0;
        if (!r.verified) continue;  // failures are counted, never timed
        ++solved;
        its.push_back(static_cast<double>(r.iterations));
        ms.push_back(r.time_ms);
        ag.push_back(r.us_agents);
        pa.push_back(r.us_pairs);
        se.push_back(r.us_serial);
        to.push_back(r.us_total);
        qp.push_back(static_cast<double>(r.qp_iterations) / static_cast<double>(r.iterations));
        maps.push_back(static_cast<double>(r.map_answers) / static_cast<double>(r.agent_updates));
      }
      if (threads == threads_list.front()) median_ms[n] = median(ms);
      std::printf("| %d | %d | %d/%zu | %.0f | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f | %.1f %% | %d |\n", n, threads,
                  solved, rs.size(), median(its), median(ms), median(ag), median(pa), median(se), median(to),
                  median(qp), 100.0 * median(maps), solo);
    }
  std::printf("\nMedians over the solved runs. µs/it: wall time of the phase over the run's ADMM iterations "
              "(agents: maps, qpOASES, Hessian rebuilds, Anderson's point written back; pairs: pair steps, "
              "Anderson's gathers and partial sums; serial: residuals, Anderson's decision, period ends). Runs "
              "gone single-thread: the thread team waited more than it worked and thread 0 finished alone "
              "(same results).\n");
  std::printf("Machine: two threads ran twice a compute kernel's work in %.2fx (before the runs) and %.2fx "
              "(after) the time of one thread running it once; 1.00x = two free cores, 2.00x = one core's worth.\n",
              capacity_before, parallel_capacity());
  if (agents.size() >= 2) {
    const int lo = agents.front(), hi = agents.back();
    std::printf("Cost growth %d -> %d agents (%d thread%s, median ms): N^%.2f\n", lo, hi, threads_list.front(),
                threads_list.front() == 1 ? "" : "s",
                std::log(median_ms[hi] / median_ms[lo]) / std::log(static_cast<double>(hi) / lo));
  }
  return 0;
}
