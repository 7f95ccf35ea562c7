// The paper's "HPIPM Convergence Analysis" at 4 agents: collision pairs {0,1} only, {2,3}
// only, both, and all pairs; per case and HPIPM mode the SQP status, iterations, the last
// QP's HPIPM exit (residuals), terminal error — next to OSQP on the same case and GLPK's LP
// feasibility check of the first QP's constraint set (independent of every QP solver).
//   hpipm_analysis --agents 4 --seed 0 --csv docs/hpipm_analysis.csv
#include <CLI/CLI.hpp>
#include <tuple>
#include <cstdio>
#include <fstream>
#include <memory>

#include "lp_feasibility.hpp"
#include "turboadmm/backends/centralized/hpipm_backend.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;

namespace {

struct Case {
  std::string name;
  std::vector<AgentPair> pairs;
};

SqpResult solve_with(const Problem& p, std::unique_ptr<QpBackend> backend) {
  SqpSolver sqp(std::move(backend));
  sqp.setup(p);
  return sqp.solve();
}

// The SQP's first QP: the reference, coincident pairs tie-broken (SqpSettings defaults).
SparseQP first_qp(const Problem& p) {
  return build_centralized_qp(p, linearize_pairs(p, reference_trajectory(p), SqpSettings{}.first_linearization(p)));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"HPIPM on selected collision pairs (the paper's HPIPM analysis), with GLPK feasibility"};
  int agents = 4;
  std::uint64_t seed = 0;
  std::string csv_path;
  app.add_option("--agents", agents, "crossing size (the paper: 4)");
  app.add_option("--seed", seed, "scenario seed");
  app.add_option("--csv", csv_path, "one row per run");
  CLI11_PARSE(app, argc, argv);

  const Problem full = make_crossing(agents, seed);
  std::vector<Case> cases = {{"pair {0,1}", {{0, 1}}}, {"pair {2,3}", {{2, 3}}}, {"pairs {0,1},{2,3}", {{0, 1}, {2, 3}}},
                             {"all pairs", full.pairs}};
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "case,solver,x0,status,sqp_iterations,objective,min_separation,mean_terminal_error,last_qp_status,"
           "lp_feasible_first_qp\n";
  }
  std::printf("| case | LP feasible (GLPK, first QP) | solver | x0 | status | SQP its | objective | terminal error m | "
              "last QP exit |\n|---|---|---|---|---|---:|---:|---:|---|\n");
  for (const Case& c : cases) {
    Problem p = full;
    p.pairs = c.pairs;
    const bench::LpFeasibility lp = bench::check_feasibility(first_qp(p));
    const std::string lp_text =
        lp.glpk_status + (lp.feasible ? " (violation " + std::to_string(lp.max_violation) + ")" : "");
    auto report = [&](const std::string& solver, const std::string& x0, const SqpResult& r) {
      const std::string last = r.history.empty() ? "" : r.history.back().qp.solver_status;
      std::printf("| %s | %s | %s | %s | %s | %d | %.6g | %.4f | %s |\n", c.name.c_str(), lp_text.c_str(),
                  solver.c_str(), x0.c_str(), to_string(r.status), r.iterations, r.objective, r.mean_terminal_error,
                  last.c_str());
      if (csv)
        csv << '"' << c.name << "\"," << solver << ',' << x0 << ',' << to_string(r.status) << ',' << r.iterations << ','
            << r.objective << ',' << r.min_separation.distance << ',' << r.mean_terminal_error << ",\"" << last
            << "\"," << (lp.feasible ? 1 : 0) << '\n';
    };
    report("osqp", "-", turboadmm::solve(p, "osqp"));
    for (HpipmMode mode : {HpipmMode::SpeedAbs, HpipmMode::Balance, HpipmMode::Robust})
      for (bool eliminate : {true, false}) {
        HpipmSettings s;
        s.mode = mode;
        s.eliminate_initial_state = eliminate;
        report(std::string("hpipm ") + to_string(mode), eliminate ? "eliminated" : "box lbx=ubx",
               solve_with(p, std::make_unique<HpipmBackend>(s)));
      }
    // The diverging case (SPEED_ABS, x_0 as a box), with the knobs a user would try next.
    for (const auto& [label, mu0, iter_max] : {std::tuple<const char*, double, int>{"mu0=100", 100.0, 100},
                                               {"mu0=1e4", 1e4, 100},
                                               {"iter_max=1000", 10.0, 1000}}) {
      HpipmSettings s;
      s.mode = HpipmMode::SpeedAbs;
      s.eliminate_initial_state = false;
      s.mu0 = mu0;
      s.max_iterations = iter_max;
      report(std::string("hpipm speed_abs ") + label, "box lbx=ubx", solve_with(p, std::make_unique<HpipmBackend>(s)));
    }
  }
  return 0;
}
