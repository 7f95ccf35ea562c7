// Side-by-side benchmark (docs/design.md §7): every solver through the same SQP loop on
// crossing-N × seeds, interleaved per scenario, one CSV row per run. Failures are recorded
// with their status and never timed; a solver whose run exceeds --time-budget-s is skipped
// (and recorded as skipped) for the rest of that size and all larger sizes.
//   bench_compare --agents 2,4,6,10,14,20 --seeds 20 --threads-list 1,2 --csv docs/benchmarks.csv
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include "bench_stats.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;

namespace {

// A solver of --solvers: a spec, optionally suffixed "@sqp" or "@admm" for the outer loop
// (default: each solver's own, the ADMM loop for the ADMM solvers; "turbo@sqp" is the paper's).
struct SolverChoice {
  std::string spec;
  OuterLoop outer = OuterLoop::Auto;
};

SolverChoice parse_solver(const std::string& name) {
  const auto at = name.rfind('@');
  if (at == std::string::npos) return {name, OuterLoop::Auto};
  return {name.substr(0, at), outer_loop_from_string(name.substr(at + 1))};
}

std::unique_ptr<QpBackend> make_solver(const std::string& spec, int threads) {
  if (backend_info(parse_backend_spec(spec).solver).kind != BackendKind::Admm) return make_backend(spec);
  AdmmSettings s;
  s.threads = threads;
  return make_backend(spec, s);
}

// Largest violation of the original problem: collision shortfall, boxes, dynamics.
double max_violation(const Problem& p, const SqpResult& r) {
  if (r.trajectory.empty()) return NAN;
  return std::max({0.0, -r.min_separation.clearance(), r.bound_violation, r.dynamics_residual});
}

struct Row {
  std::string scenario, solver, status;
  std::uint64_t seed = 0;
  int threads = 1, sqp_iterations = 0;
  long qp_iterations = 0, inner_iterations = 0;
  double time_ms = NAN, objective = NAN, violation = NAN, separation = NAN, terminal = NAN;
  bool ok = false;
};

Row run(const Problem& p, const std::string& scenario, std::uint64_t seed, const std::string& solver, int threads) {
  const SolverChoice choice = parse_solver(solver);
  SqpSettings settings;
  settings.outer = choice.outer;
  Solver sqp(make_solver(choice.spec, threads), settings);
  sqp.setup(p);
  const SqpResult r = sqp.solve();
  Row row;
  row.scenario = scenario;
  row.seed = seed;
  row.solver = solver;
  row.threads = threads;
  row.status = to_string(r.status);
  row.sqp_iterations = r.iterations;
  const SqpTotals totals = iteration_totals(r);
  row.qp_iterations = totals.qp_iterations;
  row.inner_iterations = totals.inner_iterations;
  row.time_ms = 1e3 * r.solve_time_s;
  row.objective = r.objective;
  row.violation = max_violation(p, r);
  row.separation = r.min_separation.distance;
  row.terminal = r.mean_terminal_error;
  row.ok = is_solved(r.status) && r.min_separation.clearance() >= -1e-6;
  return row;
}

// A run not made (size limit, time budget, solver unavailable): recorded, never timed.
Row skipped_row(const std::string& scenario, std::uint64_t seed, const std::string& solver, int threads,
                const char* status) {
  Row r;
  r.scenario = scenario, r.seed = seed, r.solver = solver, r.threads = threads, r.status = status;
  return r;
}

void write_row(std::ofstream& csv, const Row& r) {
  csv << r.scenario << ',' << r.seed << ',' << r.solver << ',' << r.threads << ',' << r.status << ','
      << (r.ok ? 1 : 0) << ',' << r.sqp_iterations << ',' << r.qp_iterations << ',' << r.inner_iterations << ','
      << r.time_ms << ',' << r.objective << ',' << r.violation << ',' << r.separation << ','
      << r.terminal << '\n';
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"TurboADMM against the centralized solvers, same SQP loop, same scenarios"};
  std::vector<int> agents{2, 4, 6, 10, 14, 20}, threads_list{1, 2};
  std::vector<std::string> solvers = backend_names();
  int seeds = 20;
  double budget_s = 60.0;
  std::string csv_path;
  app.add_option("--agents", agents, "crossing sizes")->delimiter(',');
  app.add_option("--solvers", solvers, "solvers (default: all), each a name or name:key=value:… spec")
      ->delimiter(',');
  app.add_option("--seeds", seeds, "seeds 0..K-1");
  app.add_option("--threads-list", threads_list, "thread counts of the ADMM solvers (centralized ones: 1)")
      ->delimiter(',');
  app.add_option("--time-budget-s", budget_s, "a run longer than this retires the solver for this and larger N");
  std::vector<std::string> size_limits;
  app.add_option("--max-agents", size_limits, "solver=N: do not run solver above N agents (recorded as skipped)")
      ->delimiter(',');
  app.add_option("--csv", csv_path, "one row per run")->required();
  CLI11_PARSE(app, argc, argv);

  std::ofstream csv(csv_path);
  csv << "scenario,seed,solver,threads,status,ok,sqp_iterations,qp_iterations,inner_iterations,time_ms,objective,"
         "max_violation,min_separation,mean_terminal_error\n";
  std::map<std::string, int> max_agents;
  for (const std::string& limit : size_limits) {
    const auto eq = limit.rfind('=');  // specs contain '=' too: the last one splits
    if (eq == std::string::npos) {
      std::fprintf(stderr, "--max-agents: expected solver=N, got '%s'\n", limit.c_str());
      return 2;
    }
    max_agents[limit.substr(0, eq)] = std::stoi(limit.substr(eq + 1));
  }
  for (const std::string& solver : solvers) {  // reject a bad spec before hours of runs
    try {
      const SolverChoice choice = parse_solver(solver);
      SqpSettings settings;
      settings.outer = choice.outer;
      Solver check(make_solver(choice.spec, 1), settings);  // also refuses admm with a centralized solver
    } catch (const InvalidInputError& e) {
      std::fprintf(stderr, "--solvers: %s\n", e.what());
      return 2;
    }
  }
  std::set<std::string> retired, unavailable, admm_solvers;
  for (const std::string& solver : solvers)
    if (backend_info(parse_backend_spec(parse_solver(solver).spec).solver).kind == BackendKind::Admm)
      admm_solvers.insert(solver);
  for (int n : agents) {
    const std::string scenario = "crossing-" + std::to_string(n);
    for (int seed = 0; seed < seeds; ++seed) {
      const Problem p = make_crossing(n, static_cast<std::uint64_t>(seed));
      for (const std::string& solver : solvers)
        for (int threads : threads_list) {
          const bool admm = admm_solvers.count(solver) != 0;
          if (!admm && threads != threads_list.front()) continue;  // single-threaded libraries
          const int t = admm ? threads : 1;
          const bool too_large = max_agents.count(solver) && n > max_agents[solver];
          if (retired.count(solver) || too_large) {
            write_row(csv, skipped_row(scenario, seed, solver, t,
                                       too_large                  ? "skipped_size_limit"
                                       : unavailable.count(solver) ? "skipped_unavailable"
                                                                   : "skipped_time_budget"));
            continue;
          }
          Row row;
          try {
            row = run(p, scenario, seed, solver, t);
          } catch (const SolverUnavailableError& e) {  // e.g. MOSEK without a licence: say why, once
            std::fprintf(stderr, "%s: skipped for every size: %s\n", solver.c_str(), e.what());
            unavailable.insert(solver);
            retired.insert(solver);
            write_row(csv, skipped_row(scenario, seed, solver, t, "skipped_unavailable"));
            continue;
          }
          write_row(csv, row);
          csv.flush();
          std::fprintf(stderr, "%s seed %d %-8s t%d: %-16s %3d SQP %9.1f ms\n", scenario.c_str(), seed,
                       solver.c_str(), t, row.status.c_str(), row.sqp_iterations, row.time_ms);
          if (row.time_ms > 1e3 * budget_s) retired.insert(solver);
        }
    }
  }
  return 0;
}
