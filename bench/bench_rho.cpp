// ADMM penalty sweep: total ADMM iterations of the full SQP solve (deterministic) for a grid
// of ρ and over-relaxation α, the evidence behind AdmmSettings' defaults.
//   bench_rho --agents 6,10,14 --csv docs/rho_sweep.csv
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <vector>

#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;

int main(int argc, char** argv) {
  CLI::App app{"ADMM iterations over a grid of rho and alpha (TurboADMM, full SQP solve)"};
  std::vector<int> agents = {6, 10, 14};
  std::vector<double> rhos = {1, 2, 3, 5, 8, 12.5, 20}, alphas = {1.0, 1.6, 1.8};
  std::uint64_t seed = 0;
  std::string csv_path;
  app.add_option("--agents", agents, "crossing sizes")->delimiter(',');
  app.add_option("--rho", rhos, "penalties")->delimiter(',');
  app.add_option("--alpha", alphas, "over-relaxation factors")->delimiter(',');
  app.add_option("--seed", seed, "scenario seed");
  app.add_option("--csv", csv_path, "one row per run");
  CLI11_PARSE(app, argc, argv);

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scenario,seed,rho,alpha,status,sqp_iterations,admm_iterations,solve_time_ms\n";
  }
  std::map<std::pair<double, double>, std::map<int, std::string>> cells;
  for (int n : agents) {
    const Problem p = make_crossing(n, seed);
    for (double rho : rhos)
      for (double alpha : alphas) {
        AdmmSettings s;
        s.rho = rho;
        s.over_relaxation = alpha;
        SqpSolver solver(std::make_unique<AdmmBackend>(s));
        solver.setup(p);
        const SqpResult r = solver.solve();
        const long admm = iteration_totals(r).qp_iterations;
        const bool ok = is_solved(r.status);
        if (csv) {
          csv << "crossing-" << n << ',' << seed << ',' << rho << ',' << alpha << ',' << to_string(r.status) << ','
              << r.iterations << ',' << admm << ',' << 1e3 * r.solve_time_s << '\n';
        }
        cells[{rho, alpha}][n] = ok ? std::to_string(admm) : std::string("failed (") + to_string(r.status) + ")";
        std::fprintf(stderr, "N=%d rho=%g alpha=%g: %s, %d SQP, %ld ADMM iterations\n", n, rho, alpha,
                     to_string(r.status), r.iterations, admm);
      }
  }
  std::printf("| ρ | α |");
  for (int n : agents) std::printf(" ADMM its N=%d |", n);
  std::printf("\n|---:|---:|");
  for (std::size_t k = 0; k < agents.size(); ++k) std::printf("---:|");
  std::printf("\n");
  for (const auto& [key, row] : cells) {
    std::printf("| %g | %g |", key.first, key.second);
    for (int n : agents) std::printf(" %s |", row.at(n).c_str());
    std::printf("\n");
  }
  return 0;
}
