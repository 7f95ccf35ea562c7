// Ablation of the ADMM backend's per-agent QP solver on crossing-N (docs/design.md §7,
// §4.3): base (cold qpOASES init every ADMM iteration), hotstart (init once,
// hotstart after), turbo-paper (hotstart whose first init starts at the Riccati solution:
// the paper's TurboADMM, riccati_shortcut = working_set_reuse = false) and turbo (the library
// default: Riccati answers every agent QP whose boxes are inactive, then qpOASES's last
// working set is tried as an affine solution; qpOASES runs only when the working set changes).
// Variants interleaved within each (N, seed, repeat), order rotated every repeat; every run
// recorded; failures counted, never timed.
//   bench_ablation --agents 2,4,6,10,14 --seeds 1 --repeats 3 --csv docs/ablation.csv
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_stats.hpp"
#include "turboadmm/turboadmm.hpp"

using namespace turboadmm;
using bench::median;

namespace {

struct Variant {
  std::string name;
  AdmmVariant variant;
  bool riccati_shortcut;
  bool working_set_reuse;
};

const std::vector<Variant>& all_variants() {
  // riccati_shortcut and working_set_reuse act on the turbo variant only.
  static const std::vector<Variant> v{{"base", AdmmVariant::Base, true, true},
                                      {"hotstart", AdmmVariant::Hotstart, true, true},
                                      {"turbo-paper", AdmmVariant::Turbo, false, false},
                                      {"turbo-riccati", AdmmVariant::Turbo, true, false},
                                      {"turbo", AdmmVariant::Turbo, true, true}};
  return v;
}

struct Run {
  bool ok = false;
  Status status = Status::Unsolved;
  int sqp_iterations = 0;
  long admm_iterations = 0;
  long qp_iterations = 0;
  long fallbacks = 0;
  double time_s = 0.0;
  double objective = 0.0;
  double min_separation = 0.0;
  double terminal_error = 0.0;
};

bool same_counts(const Run& a, const Run& b) {
  return a.status == b.status && a.sqp_iterations == b.sqp_iterations && a.admm_iterations == b.admm_iterations &&
         a.qp_iterations == b.qp_iterations && a.fallbacks == b.fallbacks;
}

Run run_once(const Problem& p, const AdmmSettings& s, OuterLoop outer) {
  SqpSettings settings;
  settings.outer = outer;
  Solver solver(std::make_unique<AdmmBackend>(s), settings);
  solver.setup(p);
  const SqpResult r = solver.solve();
  Run run;
  run.status = r.status;
  run.ok = is_solved(r.status) && r.min_separation.clearance() >= -1e-6;
  run.sqp_iterations = r.iterations;
  const SqpTotals totals = iteration_totals(r);
  run.admm_iterations = totals.qp_iterations;
  run.qp_iterations = totals.inner_iterations;
  run.fallbacks = totals.hotstart_fallbacks;
  run.time_s = r.solve_time_s;
  run.objective = r.objective;
  run.min_separation = r.min_separation.distance;
  run.terminal_error = r.mean_terminal_error;
  return run;
}

// "a" when every variant agrees, "a/b/c/d" (with a '*') when not; "-" for skipped variants.
template <class F>
std::string joined(const std::vector<std::string>& names, const std::map<std::string, std::vector<Run>>& runs,
                   F value, bool* differ) {
  std::vector<std::string> parts;
  bool all_same = true;
  std::string first;
  for (const auto& n : names) {
    auto it = runs.find(n);
    if (it == runs.end() || it->second.empty()) {
      parts.push_back("-");
      continue;
    }
    const std::string v = value(it->second.front());
    if (first.empty()) first = v;
    else if (v != first) all_same = false;
    parts.push_back(v);
  }
  if (differ) *differ = !all_same;
  if (all_same) return first.empty() ? "-" : first;
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? "/" : "") + parts[i];
  return s + " *";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Ablation of the ADMM backend's per-agent QP solver (base / hotstart / turbo-paper / turbo)"};
  std::vector<int> agents{2, 4, 6, 10, 14};
  std::vector<std::string> variant_names{"base", "hotstart", "turbo-paper", "turbo"};
  int seeds = 1, repeats = 3, threads = 1, max_base_agents = 14, base_repeats = -1;
  bool paper_rho = false;
  std::string csv_path;
  app.add_option("--agents", agents, "crossing-N sizes")->delimiter(',');
  app.add_option("--variants", variant_names, "subset of base,hotstart,turbo-paper,turbo-riccati,turbo")->delimiter(',');
  app.add_option("--seeds", seeds, "runs k = 0..seeds-1 (seed = k)");
  app.add_option("--repeats", repeats, "timed repetitions of each run");
  app.add_option("--threads", threads, "ADMM threads");
  app.add_option("--max-base-agents", max_base_agents, "skip the base variant above this N");
  app.add_option("--base-repeats", base_repeats, "repetitions of the base variant (default: --repeats)");
  app.add_flag("--paper-rho", paper_rho, "rho = 12.5, over_relaxation = 1.0 (the paper's rho = 25 in its cost scaling)");
  std::string form = "condensed";
  app.add_option("--form", form, "qpOASES form of the agent QPs: condensed (default) or sparse (the paper's: "
                                 "dynamics as equality rows, so the Riccati costates warm-start their multipliers)")
      ->check(CLI::IsMember({"condensed", "sparse"}));
  app.add_option("--csv", csv_path, "write one row per run");
  std::string outer_name = "sqp";
  app.add_option("--outer", outer_name, "outer loop: sqp (the paper's tables, default) or admm (re-linearizing ADMM)")
      ->check(CLI::IsMember({"sqp", "admm"}));
  CLI11_PARSE(app, argc, argv);
  const OuterLoop outer = outer_loop_from_string(outer_name);
  if (base_repeats < 0) base_repeats = repeats;

  std::vector<Variant> variants;
  for (const auto& name : variant_names) {
    auto it = std::find_if(all_variants().begin(), all_variants().end(),
                           [&](const Variant& v) { return v.name == name; });
    if (it == all_variants().end()) {
      std::fprintf(stderr, "unknown variant '%s'\n", name.c_str());
      return 2;
    }
    variants.push_back(*it);
  }

  AdmmSettings base_settings;  // library defaults
  base_settings.threads = threads;
  base_settings.qp.form = form == "sparse" ? AgentQpForm::Sparse : AgentQpForm::Condensed;
  if (paper_rho) {
    base_settings.rho = 12.5;
    base_settings.over_relaxation = 1.0;
  }

  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "scenario,seed,variant,repeat,threads,rho,alpha,status,sqp_iterations,admm_iterations,qp_iterations,"
           "hotstart_fallbacks,solve_time_ms,objective,min_separation,mean_terminal_error\n";
  }
  std::printf("# qpOASES form: %s\n", to_string(base_settings.qp.form));
  std::printf("# ADMM settings: rho %g, alpha %g, eps_abs %g, threads %d; seeds 0..%d; %d repeat(s), base %d "
              "repeat(s), base up to N = %d\n",
              base_settings.rho, base_settings.over_relaxation, base_settings.eps_abs, threads, seeds - 1, repeats,
              base_repeats, max_base_agents);

  struct Row {
    int n;
    int seed;
    std::map<std::string, std::vector<Run>> runs;  // per variant, one per repeat
  };
  std::vector<Row> rows;
  std::vector<std::string> notes;

  for (int n : agents) {
    for (int seed = 0; seed < seeds; ++seed) {
      const Problem p = make_crossing(n, seed);
      Row row{n, seed, {}};
      for (int rep = 0; rep < repeats; ++rep)
        for (std::size_t j = 0; j < variants.size(); ++j) {
          // Interleaved, and the order rotates by one every repeat: drift and a neighbour's
          // load burst hit every variant alike.
          const Variant& v = variants[(j + static_cast<std::size_t>(rep)) % variants.size()];
          if (v.variant == AdmmVariant::Base && (n > max_base_agents || rep >= base_repeats)) continue;
          AdmmSettings s = base_settings;
          s.variant = v.variant;
          s.riccati_shortcut = v.riccati_shortcut;
          s.working_set_reuse = v.working_set_reuse;
          const Run r = run_once(p, s, outer);
          row.runs[v.name].push_back(r);
          std::fprintf(stderr, "crossing-%d seed %d rep %d %-11s %-14s sqp %d admm %ld qp %ld fb %ld %.1f ms\n", n,
                       seed, rep, v.name.c_str(), to_string(r.status), r.sqp_iterations, r.admm_iterations,
                       r.qp_iterations, r.fallbacks, 1e3 * r.time_s);
          if (csv) {
            csv << "crossing-" << n << ',' << seed << ',' << v.name << ',' << rep << ',' << threads << ','
                << s.rho << ',' << s.over_relaxation << ',' << to_string(r.status) << ',' << r.sqp_iterations
                << ',' << r.admm_iterations << ',' << r.qp_iterations << ',' << r.fallbacks << ','
                << 1e3 * r.time_s << ',' << r.objective << ',' << r.min_separation << ',' << r.terminal_error
                << '\n';
            csv.flush();
          }
        }
      for (const auto& [name, runs] : row.runs)
        for (std::size_t i = 1; i < runs.size(); ++i)
          if (!same_counts(runs[0], runs[i]))
            notes.push_back("crossing-" + std::to_string(n) + " seed " + std::to_string(seed) + " " + name +
                            ": repeat " + std::to_string(i) + " differs from repeat 0 (status/iterations)");
      rows.push_back(std::move(row));
    }
  }

  // Markdown table: one row per (N, seed); iteration counts are those of repeat 0.
  std::vector<std::string> names;
  for (const auto& v : variants) names.push_back(v.name);
  std::string head = "| N | seed | SQP its | ADMM its |";
  std::string sep = "|---:|---:|---:|---:|";
  for (const auto& n : names) head += " conv " + n + " |", sep += ":---:|";
  for (const auto& n : names) head += " QP its " + n + " |", sep += "---:|";
  for (const auto& n : names) head += " ms " + n + " |", sep += "---:|";
  for (const auto& n : names) head += " fb " + n + " |", sep += "---:|";
  std::printf("\n%s\n%s\n", head.c_str(), sep.c_str());
  for (const auto& row : rows) {
    bool sqp_differ = false, admm_differ = false;
    const std::string sqp =
        joined(names, row.runs, [](const Run& r) { return std::to_string(r.sqp_iterations); }, &sqp_differ);
    const std::string admm =
        joined(names, row.runs, [](const Run& r) { return std::to_string(r.admm_iterations); }, &admm_differ);
    const std::string where = "crossing-" + std::to_string(row.n) + " seed " + std::to_string(row.seed);
    if (sqp_differ) notes.push_back(where + ": SQP iterations differ between variants (" + sqp + ")");
    if (admm_differ) notes.push_back(where + ": ADMM iterations differ between variants (" + admm + ")");
    std::string line = "| " + std::to_string(row.n) + " | " + std::to_string(row.seed) + " | " + sqp + " | " + admm + " |";
    auto cell = [&](const std::string& n, auto f) -> std::string {
      auto it = row.runs.find(n);
      if (it == row.runs.end() || it->second.empty()) return " - |";
      return " " + f(it->second) + " |";
    };
    for (const auto& n : names)
      line += cell(n, [](const std::vector<Run>& rs) {
        const bool all_ok = std::all_of(rs.begin(), rs.end(), [](const Run& r) { return r.ok; });
        return std::string(all_ok ? "yes" : "no (" + std::string(to_string(rs.front().status)) + ")");
      });
    for (const auto& n : names)
      line += cell(n, [](const std::vector<Run>& rs) { return std::to_string(rs.front().qp_iterations); });
    for (const auto& n : names)
      line += cell(n, [](const std::vector<Run>& rs) {
        std::vector<double> t;
        for (const auto& r : rs)
          if (r.ok) t.push_back(1e3 * r.time_s);
        if (t.empty()) return std::string("failed");
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.1f", median(t));
        return std::string(buf);
      });
    for (const auto& n : names)
      line += cell(n, [](const std::vector<Run>& rs) { return std::to_string(rs.front().fallbacks); });
    std::printf("%s\n", line.c_str());
  }
  std::printf("\nms: median wall time (setup + SQP loop) over the converged repeats; fb: hotstart fallbacks.\n");
  if (notes.empty()) std::printf("Iteration counts identical across repeats; SQP and ADMM iterations identical across variants.\n");
  for (const auto& note : notes) std::printf("NOTE: %s\n", note.c_str());
  return 0;
}
