// turboadmm: command-line front end.
//   turboadmm solve [--agents N | --scenario FILE] [--seed S] [--solver NAME] [--threads K] [--json OUT] …
//   turboadmm scenario --agents N [--seed S] --out FILE
//   turboadmm solvers
// Exit codes: 0 solved, 1 solve failed (status printed), 2 invalid input or usage.

#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>

#include "turboadmm/turboadmm.hpp"

namespace {

using namespace turboadmm;

struct ProblemSource {
  int agents = 14;
  std::string scenario_file;
  std::uint64_t seed = 0;

  void add_to(CLI::App& cmd) {
    auto* agents_opt = cmd.add_option("--agents,-n", agents, "crossing-N scenario with N agents (default 14)")
                           ->check(CLI::PositiveNumber);
    cmd.add_option("--scenario,-s", scenario_file, "scenario JSON file")->excludes(agents_opt);
    cmd.add_option("--seed", seed, "seed of the crossing scenario's perturbation (default 0)");
  }
  Problem load() const { return scenario_file.empty() ? make_crossing(agents, seed) : read_scenario_file(scenario_file); }
};

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw InvalidInputError(path, "cannot open for writing");
  out << text << '\n';
}

struct SolveOptions {
  std::string solver = "turbo", json_out, qps_out;
  int max_sqp = SqpSettings{}.max_iterations;
  bool quiet = false, no_trajectories = false, show_history = false;
  AdmmSettings admm;
  std::string projection = "half-space";

  void add_to(CLI::App& cmd) {
    cmd.add_option("--solver", solver,
                   "QP solver of the SQP loop (default turbo), with settings as name:key=value:… "
                   "(e.g. osqp:eps_abs=1e-5; `turboadmm solvers` lists the keys)");
    cmd.add_option("--max-sqp-iterations", max_sqp, "SQP iteration limit")->check(CLI::PositiveNumber);
    cmd.add_option("--json", json_out, "write the result (and trajectories) as JSON");
    cmd.add_flag("--no-trajectories", no_trajectories, "leave trajectories out of the JSON");
    cmd.add_option("--export-qp", qps_out, "write the convexified QP at the solution as a QPS file");
    cmd.add_flag("--quiet,-q", quiet, "print nothing");
    cmd.add_flag("--history", show_history, "print one line per SQP iteration");
    auto* g = cmd.add_option_group("ADMM", "settings of the turbo / hotstart / base solvers");
    g->add_option("--threads", admm.threads, "OpenMP threads over agents and pairs (default 1)")
        ->check(CLI::PositiveNumber);
    g->add_option("--rho", admm.rho, "ADMM penalty, ½-scaled cost (default 5; the paper's 25 is 12.5 here)");
    g->add_option("--over-relaxation", admm.over_relaxation, "over-relaxation α in (0, 2) (default 1.6)");
    g->add_option("--admm-eps", admm.eps_abs, "absolute residual tolerance (default 1e-4)");
    g->add_option("--admm-max-iterations", admm.max_iterations, "ADMM iterations per QP");
    g->add_option("--projection", projection, "pair set: half-space (default) or exact (non-convex)")
        ->check(CLI::IsMember({"half-space", "exact"}));
  }

  std::unique_ptr<QpBackend> make_solver_backend() const {
    AdmmSettings s = admm;
    s.projection = projection == "exact" ? PairProjection::Exact : PairProjection::HalfSpace;
    return make_backend_from_spec(solver, s);
  }
};

int run_solve(const ProblemSource& source, const SolveOptions& o) {
  const std::string &json_out = o.json_out, &qps_out = o.qps_out;
  const bool quiet = o.quiet, with_trajectories = !o.no_trajectories, show_history = o.show_history;
  const Problem problem = source.load();
  SqpSettings settings;
  settings.max_iterations = o.max_sqp;
  SqpSolver solver(o.make_solver_backend(), settings);
  solver.setup(problem);
  const SqpResult result = solver.solve();
  if (!quiet && show_history) std::cout << history_table(result);
  if (!quiet) std::cout << result_summary(problem, result);
  if (!json_out.empty()) write_text(json_out, result_to_json(problem, result, with_trajectories));
  if (!qps_out.empty()) {
    // The QP convexified around the returned trajectory (around the reference if none).
    const Trajectory& point = result.trajectory.empty() ? reference_trajectory(problem) : result.trajectory;
    write_qps_file(build_centralized_qp(problem, linearize_pairs(problem, point)), qps_out);
  }
  return is_solved(result.status) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"TurboADMM: collision-free trajectories for many agents (version " TURBOADMM_VERSION ")"};
  app.set_version_flag("--version", TURBOADMM_VERSION);  // prints the bare number (tests compare it)
  app.require_subcommand(1);

  ProblemSource solve_source;
  SolveOptions solve_options;
  auto* solve = app.add_subcommand("solve", "solve a scenario and print a summary");
  solve_source.add_to(*solve);
  solve_options.add_to(*solve);

  ProblemSource scenario_source;
  std::string scenario_out;
  auto* scenario = app.add_subcommand("scenario", "write a crossing-N scenario as a JSON file");
  scenario->add_option("--agents,-n", scenario_source.agents, "number of agents")->check(CLI::PositiveNumber);
  scenario->add_option("--seed", scenario_source.seed, "perturbation seed");
  scenario->add_option("--out,-o", scenario_out, "output file")->required();

  auto* solvers = app.add_subcommand("solvers", "list the available QP solvers");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*solve) return run_solve(solve_source, solve_options);
    if (*scenario) {
      const Problem p = make_crossing(scenario_source.agents, scenario_source.seed);
      validate(p);
      write_scenario_file(p, scenario_out,
                          "crossing-" + std::to_string(scenario_source.agents) + "-seed" + std::to_string(scenario_source.seed));
      return 0;
    }
    if (*solvers) {
      for (const auto& name : backend_names()) {
        std::cout << name;
        const auto keys = backend_option_keys(name);
        for (std::size_t k = 0; k < keys.size(); ++k) std::cout << (k ? ", " : "  options: ") << keys[k];
        std::cout << '\n';
      }
      return 0;
    }
  } catch (const InvalidInputError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 2;
  } catch (const SolverUnavailableError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 3;
  }
  return 0;
}
