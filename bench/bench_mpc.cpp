// Closed-loop MPC (mpc/mpc_simulation.hpp) on crossing-N and the random families: solvers and
// thread counts interleaved within each seed, every run recorded. Step times are pooled over the
// runs' warm steps (the steps after the first, cold solve, whose time stands apart); a step that
// fell back is counted, never timed as a success; collisions at and between the samples are the
// plant's, recomputed by the simulation from its states.
//   bench_mpc --scenarios crossing-6,crossing-14 --solvers turbo:threads=1,osqp --seeds 20 --csv mpc.csv
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "bench_stats.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;

namespace {

// "crossing-14", "swap-8", …: family and size.
Problem scenario(const std::string& name, std::uint64_t seed) {
  const auto dash = name.rfind('-');
  if (dash == std::string::npos) throw InvalidInputError("--scenarios", "expected family-N, got " + name);
  const std::string family = name.substr(0, dash);
  const int n = std::stoi(name.substr(dash + 1));
  if (family == "crossing") return make_crossing(n, seed);
  return make_scenario(scenario_family_from_string(family), n, seed);
}

double nearest_rank(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t k = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<size_t>(k, 1, v.size()) - 1];
}

struct Pool {
  std::vector<double> warm_ms, first_ms;
  int runs = 0, steps = 0, solved_steps = 0, fallbacks = 0, stopped_early = 0;
  int runs_with_fallback = 0, collisions = 0, collisions_between = 0, goals = 0, agents = 0;
  double min_between = INFINITY, min_at_samples = INFINITY;
  long warm_admm_iterations = 0;
};

void add(Pool& pool, const MpcResult& r) {
  const MpcSummary& s = r.summary;
  ++pool.runs;
  pool.steps += s.steps;
  pool.solved_steps += s.solved_steps;
  pool.fallbacks += s.fallbacks;
  pool.stopped_early += s.time_limited_steps;
  pool.runs_with_fallback += s.fallbacks > 0;
  pool.collisions += s.collisions;
  pool.collisions_between += s.collisions_between;
  pool.goals += s.goals_reached;
  pool.agents += s.agents;
  pool.min_between = std::min(pool.min_between, s.min_separation_between);
  pool.min_at_samples = std::min(pool.min_at_samples, s.min_separation);
  pool.first_ms.push_back(1e3 * s.first_step_time_s);
  for (const MpcStepRecord& k : r.steps)
    if (k.step > 0) {
      pool.warm_ms.push_back(1e3 * k.step_time_s);
      pool.warm_admm_iterations += k.admm_iterations;
    }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Closed-loop MPC: solvers interleaved per seed, warm-step times pooled"};
  std::vector<std::string> scenarios{"crossing-6", "crossing-14"};
  std::vector<std::string> solvers{"turbo:threads=1", "turbo:threads=2", "osqp"};
  std::string csv_path;
  int seeds = 20;
  bool between_samples = false;
  MpcSettings mpc;
  app.add_option("--scenarios", scenarios, "family-N list (crossing, swap, corridor, grid, random3d, hetero)")
      ->delimiter(',');
  app.add_option("--solvers", solvers, "solver specs")->delimiter(',');
  app.add_option("--seeds", seeds, "runs k = 0..seeds-1: scenario seed k, disturbance seed k");
  app.add_option("--steps", mpc.steps, "control steps per run");
  app.add_option("--disturbance", mpc.disturbance, "std dev of the plant's state noise per step");
  app.add_option("--model-mismatch", mpc.model_mismatch, "plant input gain error, relative");
  app.add_option("--safety-margin", mpc.safety_margin, "plan at d_safe + this (m)");
  app.add_option("--admm-budget", mpc.admm_iteration_budget, "ADMM iterations per warm step (0: none)");
  app.add_flag("--between-samples", between_samples, "sub-sample constraints (SqpSettings::between_samples)");
  bool no_tail_replan = false;
  app.add_flag("--no-tail-replan", no_tail_replan, "warm-start from the shifted plan as it is (MpcSettings::replan_tails off)");
  app.add_option("--csv", csv_path, "write one row per run");
  CLI11_PARSE(app, argc, argv);
  mpc.replan_tails = !no_tail_replan;

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scenario,seed,solver,steps,solved_steps,fallbacks,stopped_early,first_step_ms,median_step_ms,"
           "p99_step_ms,max_step_ms,collisions,collisions_between,min_separation,min_separation_between,"
           "goals_reached,agents\n";
  }
  std::map<std::pair<std::string, std::string>, Pool> pools;
  for (const std::string& name : scenarios)
    for (int seed = 0; seed < seeds; ++seed) {
      const Problem p = scenario(name, static_cast<std::uint64_t>(seed));
      for (const std::string& spec : solvers) {
        MpcSettings m = mpc;
        m.seed = static_cast<std::uint64_t>(seed);
        // The margin needs the spec's collision_margin key (MpcSimulation's own rule); the SQP
        // loop's solvers have no per-step ADMM budget.
        const std::string solver = parse_backend_spec(spec).solver;
        const std::vector<std::string> keys = backend_option_keys(solver);
        if (m.safety_margin > 0.0 && std::find(keys.begin(), keys.end(), "collision_margin") == keys.end()) continue;
        if (backend_info(solver).kind != BackendKind::Admm) m.admm_iteration_budget = 0;
        SqpSettings settings;
        settings.between_samples = between_samples;
        const MpcResult r = MpcSimulation(spec, settings, m).run(p);
        add(pools[{name, spec}], r);
        const MpcSummary& s = r.summary;
        if (csv.is_open())
          csv << name << ',' << seed << ',' << spec << ',' << s.steps << ',' << s.solved_steps << ',' << s.fallbacks
              << ',' << s.time_limited_steps << ',' << 1e3 * s.first_step_time_s << ','
              << 1e3 * s.median_step_time_s << ',' << 1e3 * s.p99_step_time_s << ',' << 1e3 * s.max_step_time_s
              << ',' << s.collisions << ',' << s.collisions_between << ',' << s.min_separation << ','
              << s.min_separation_between << ',' << s.goals_reached << ',' << s.agents << std::endl;
      }
    }
  std::printf("settings: %d steps per run; disturbance %g, model mismatch %g, safety margin %g m, ADMM budget %d "
              "per warm step; sub-sample constraints %s; SqpSettings defaults otherwise; seeds 0..%d\n\n",
              mpc.steps, mpc.disturbance, mpc.model_mismatch, mpc.safety_margin, mpc.admm_iteration_budget,
              between_samples ? "on" : "off", seeds - 1);
  std::printf("| scenario | solver | runs | warm steps: median / p99 / max ms | first solve median ms | "
              "steps solved | fell back (runs) | stopped early, plan followed | ADMM its per warm step | "
              "collisions at samples | between samples (min m) | goals |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& [key, pool] : pools) {
    const double warm_steps = static_cast<double>(pool.warm_ms.size());
    std::printf("| %s | %s | %d | %.2f / %.2f / %.2f | %.1f | %d/%d | %d (%d) | %d | %.1f | %d | %d (%.3f) | %d/%d |\n",
                key.first.c_str(), key.second.c_str(), pool.runs, bench::median(pool.warm_ms),
                nearest_rank(pool.warm_ms, 0.99), pool.warm_ms.empty() ? NAN : *std::max_element(pool.warm_ms.begin(), pool.warm_ms.end()),
                bench::median(pool.first_ms), pool.solved_steps, pool.steps, pool.fallbacks, pool.runs_with_fallback,
                pool.stopped_early, warm_steps > 0 ? static_cast<double>(pool.warm_admm_iterations) / warm_steps : NAN,
                pool.collisions, pool.collisions_between, pool.min_between, pool.goals, pool.agents);
  }
  return 0;
}
