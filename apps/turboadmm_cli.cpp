// turboadmm: command-line front end.
//   turboadmm solve [--agents N | --scenario FILE] [--seed S] [--solver SPEC] [--threads K] [--json OUT] …
//   turboadmm mpc [--agents N | --scenario FILE] [--steps K] [--disturbance S] [--solver SPEC] [--json OUT] …
//   turboadmm scenario [--family F] --agents N [--seed S] [--density D] --out FILE
//   turboadmm solvers [NAME]
//   turboadmm --version
// Exit codes (ExitCode below): 0 solved, 1 solve failed (status printed), 2 invalid input or
// usage, 3 the solver cannot run here, 4 internal error (out of memory, a bug).

#include <CLI/CLI.hpp>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <new>
#include <optional>
#include <sstream>
#include <thread>

#include "turboadmm/turboadmm.hpp"

namespace {

using namespace turboadmm;

enum ExitCode : int { kSolved = 0, kSolveFailed = 1, kInvalidInput = 2, kUnavailable = 3, kInternalError = 4 };

// A usage error found after CLI11's own parsing (conflicting options and the like).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Whole-text unsigned integer in [lo, hi]; CLI11 alone wraps "-1" and saturates huge values.
template <class T>
std::optional<T> parse_unsigned(const std::string& text, T lo, T hi) {
  T value{};
  if (text.empty() || text[0] == '+' || text[0] == '-') return std::nullopt;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < lo || value > hi) return std::nullopt;
  return value;
}

// CLI11 validator with a readable message (CLI::PositiveNumber prints DBL_MAX in 300 digits).
template <class T>
CLI::Validator integer_in(T lo, T hi) {
  const std::string range = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        return parse_unsigned<T>(text, lo, hi) ? std::string() : "must be " + range + ", got '" + text + "'";
      },
      "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

struct ProblemSource {
  int agents = 14;
  std::string scenario_file, family = "crossing";
  std::string seed = "0";
  FamilyOptions family_options;
  CLI::Option* agents_option = nullptr;

  void add_to(CLI::App& cmd, bool with_file) {
    agents_option = cmd.add_option("--agents,-n", agents, "number of agents of the built-in scenario (default 14)")
                        ->check(integer_in<int>(1, std::numeric_limits<int>::max()));
    auto* seed_opt = cmd.add_option("--seed", seed, "seed of the built-in scenario (default 0)")
                         ->check(integer_in<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max()));
    auto* family_opt = cmd.add_option("--family", family, "built-in scenario family (default crossing; see "
                                                          "docs/scenario-format.md)")
                           ->check(CLI::IsMember(scenario_family_names()));
    auto* density_opt = cmd.add_option("--density", family_options.density,
                                       "agents per area relative to the family's default (default 1; not crossing)")
                            ->check(CLI::Range(1e-3, 1e3));
    if (with_file)
      cmd.add_option("--scenario,-s", scenario_file, "scenario JSON file (docs/scenario-format.md)")
          ->excludes(agents_option)
          ->excludes(seed_opt)
          ->excludes(family_opt)
          ->excludes(density_opt);
  }
  std::uint64_t seed_value() const { return *parse_unsigned<std::uint64_t>(seed, 0, std::numeric_limits<std::uint64_t>::max()); }
  Problem built_in() const {
    return make_scenario(scenario_family_from_string(family), agents, seed_value(), family_options);
  }
  Problem load() const { return scenario_file.empty() ? built_in() : read_scenario_file(scenario_file); }
};

// "crossing, swap, …": the families, for the help text.
std::string family_list() {
  std::string out;
  for (const std::string& name : scenario_family_names()) out += (out.empty() ? "" : ", ") + name;
  return out;
}

// An output path must be writable before hours of solving, not after.
void require_writable(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InvalidInputError(option, "'" + path + "' is a directory");
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw InvalidInputError(option, "folder '" + parent.string() + "' does not exist");
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw InvalidInputError(path, "cannot open for writing");
  out << text << '\n';
  if (!out.flush()) throw InvalidInputError(path, "write failed");
}

// --threads, --rho, … are sugar for keys of the solver spec; SpecSugar merges them into it.
struct SpecSugar {
  const char* option;  // as on the command line
  const char* key;     // the spec key (AdmmSettings field)
  const char* help;
  std::string value;
  CLI::Option* cli = nullptr;
};

struct SolveOptions {
  std::string solver = "turbo", json_out, qps_out, outer = "auto";
  int max_sqp = SqpSettings{}.max_iterations;
  double elastic_weight = SqpSettings{}.elastic_weight;
  double time_limit = SqpSettings{}.time_limit_s;
  int progress_every = 0;
  bool progress = false, between_samples = false;
  AdmmLoopSettings admm_loop;
  bool quiet = false, no_trajectories = false, show_history = false, keep_unreachable = false, no_stall_polish = false;
  std::vector<SpecSugar> sugar = {
      {"--threads", "threads",
       "OpenMP threads over agents and pairs = threads= (default 0: as many as cores are free at setup; "
       "capped at the cores)", ""},
      {"--rho", "rho", "ADMM penalty = rho= (default 5, ½-scaled cost: the paper's 25 is 12.5 here)", ""},
      {"--over-relaxation", "over_relaxation", "over-relaxation α in (0, 2) = over_relaxation= (default 1.8)", ""},
      {"--admm-eps", "eps_abs", "absolute residual tolerance = eps_abs= (default 1e-4)", ""},
      {"--admm-max-iterations", "max_iterations", "ADMM iterations per QP = max_iterations= (default 10000)", ""},
      {"--projection", "projection", "pair set: half-space (default) or exact (non-convex) = projection=", ""}};

  void add_to(CLI::App& cmd) {
    cmd.add_option("--solver", solver,
                   "QP solver of the SQP loop (default turbo), with settings as name:key=value:… "
                   "(e.g. osqp:eps_abs=1e-5; `turboadmm solvers` lists the keys)");
    cmd.add_option("--outer", outer,
                   "outer loop: admm (re-linearize inside one ADMM run; the ADMM solvers' default), "
                   "sqp (the paper's SQP loop; the centralized solvers' only loop), auto")
        ->check(CLI::IsMember({"auto", "sqp", "admm"}));
    cmd.add_option("--relinearize-every", admm_loop.relinearize_every,
                   "ADMM outer loop: ADMM iterations between re-linearizations (default 10)")
        ->check(integer_in<int>(1, 1000000));
    cmd.add_option("--anderson-memory", admm_loop.anderson_memory,
                   "ADMM outer loop: Anderson acceleration memory, 0 = off (default 5)")
        ->check(integer_in<int>(0, 50));
    cmd.add_option("--pair-join", admm_loop.pair_join_distance,
                   "ADMM outer loop: a pair's copy rejoins the consensus within d + margin + this × d (d: the pair's distance r_i + r_j, d_safe without radii) "
                   "(default 0.5)");
    cmd.add_option("--pair-leave", admm_loop.pair_leave_distance,
                   "ADMM outer loop: a pair's copy leaves the consensus beyond d + margin + this × d "
                   "(default 2; inf: every copy always, the paper's consensus)");
    cmd.add_flag("--polish", admm_loop.polish,
                 "ADMM outer loop: end with the active-set polish — the convexified QP solved exactly on ADMM's "
                 "working sets once near tolerance (fewer ADMM iterations; off by default: not yet faster)");
    cmd.add_flag("--no-stall-polish", no_stall_polish,
                 "ADMM outer loop: do not try the active-set polish once the loop has stalled near tolerance (by "
                 "default it is tried there, every K iterations: the slowest tails end at an exact KKT point)");
    cmd.add_flag("--keep-unreachable-copies", keep_unreachable,
                 "ADMM outer loop: keep pair copies whose agents cannot meet at that step (given x0, dynamics "
                 "and boxes) in the consensus; by default they are left out");
    cmd.add_option("--max-admm-total", admm_loop.max_iterations,
                   "ADMM outer loop: ADMM iterations in total (default 20000)")
        ->check(integer_in<int>(1, std::numeric_limits<int>::max()));
    cmd.add_option("--max-sqp-iterations", max_sqp, "SQP iteration limit")
        ->check(integer_in<int>(1, std::numeric_limits<int>::max()));
    cmd.add_option("--elastic-weight", elastic_weight,
                   "first penalty of the elastic pair rows, raised ×10 up to 1e6 while converged but colliding "
                   "(default 100; inf: hard rows, the paper's loop)");  // > 0: SqpSettings::validate
    cmd.add_option("--time-limit", time_limit,
                   "wall time of a whole solve, s (default inf): at the limit the best iterate that passes the "
                   "problem's checks is returned, labelled time_limit")
        ->check(CLI::PositiveNumber);
    cmd.add_option("--json", json_out, "write the result (and trajectories) as JSON");
    cmd.add_flag("--no-trajectories", no_trajectories, "leave trajectories out of the JSON");
    cmd.add_option("--export-qp", qps_out, "write the convexified QP at the solution as a QPS file");
    cmd.add_flag("--quiet,-q", quiet, "print nothing");
    cmd.add_flag("--history", show_history, "print one line per SQP iteration");
    cmd.add_flag("--between-samples", between_samples,
                 "sub-sample constraints: the pairs keep d_safe along the motion between the samples too "
                 "(double integrators, ADMM outer loop; docs/design.md §8.3)");
    cmd.add_flag("--progress", progress, "print each outer iteration to stderr as it ends (a live view)");
    cmd.add_option("--progress-every", progress_every,
                   "with --progress, also every K ADMM iterations of the ADMM outer loop (default 0: outer iterations only)")
        ->check(integer_in<int>(0, std::numeric_limits<int>::max()));
    auto* g = cmd.add_option_group("ADMM", "shorthands for keys of the turbo / hotstart / base specs");
    for (SpecSugar& s : sugar) s.cli = g->add_option(s.option, s.value, s.help);
  }

  // The --solver spec with the shorthands merged in; a shorthand for a solver that has no
  // such key, or that contradicts the spec, is a usage error, never silently dropped.
  std::string spec() const {
    BackendSpec spec = parse_backend_spec(solver);
    const BackendInfo& info = backend_info(spec.solver);
    for (const SpecSugar& s : sugar) {
      if (s.cli->count() == 0) continue;
      if (info.kind != BackendKind::Admm)
        throw UsageError(std::string(s.option) + " applies to the ADMM solvers (turbo, hotstart, base), not to " +
                         spec.solver);
      const auto same = std::find_if(spec.options.begin(), spec.options.end(), [&](const auto& kv) { return kv.first == s.key; });
      if (same == spec.options.end()) spec.options.emplace_back(s.key, s.value);
      else if (same->second != s.value)
        throw UsageError(std::string(s.option) + " " + s.value + " conflicts with " + s.key + "=" + same->second +
                         " in --solver " + solver);
    }
    // The command line's default is every free core (the library's is 1: reproducible timing).
    const auto has_threads = [&] {
      return std::any_of(spec.options.begin(), spec.options.end(), [](const auto& kv) { return kv.first == "threads"; });
    };
    if (info.kind == BackendKind::Admm && !has_threads()) spec.options.emplace_back("threads", "0");
    return to_string(spec);
  }
};

// The outer loop's settings from the command line (solve and mpc).
SqpSettings outer_settings(const SolveOptions& o, const std::string& spec) {
  SqpSettings settings;
  settings.max_iterations = o.max_sqp;
  settings.elastic_weight = o.elastic_weight;
  settings.time_limit_s = o.time_limit;
  settings.observe_every = o.progress_every;
  settings.between_samples = o.between_samples;
  if (std::isfinite(o.elastic_weight)) settings.elastic_weight_max = std::max(o.elastic_weight, settings.elastic_weight_max);
  settings.outer = outer_loop_from_string(o.outer);
  settings.admm_loop = o.admm_loop;
  settings.admm_loop.exclude_unreachable_copies = !o.keep_unreachable;
  settings.admm_loop.polish_after_stall = !o.no_stall_polish;
  const bool admm_spec = backend_info(parse_backend_spec(spec).solver).kind == BackendKind::Admm;
  if (settings.outer == OuterLoop::Admm && !admm_spec)
    throw UsageError("--outer admm needs an ADMM solver (turbo, hotstart or base), not " + o.solver);
  return settings;
}

// --progress: one line per observer call on stderr, flushed (a live view of a long solve).
SolveObserver progress_printer() {
  return [](const SolveProgress& p) {
    std::ostringstream line;
    line.setf(std::ios::scientific);
    line.precision(2);
    line << (p.event == ProgressEvent::OuterIteration ? "outer " : "  admm ") << std::setw(4) << p.outer_iteration
         << "  ADMM its " << std::setw(6) << p.admm_iterations << "  t " << std::fixed << std::setprecision(1)
         << std::setw(8) << 1e3 * p.elapsed_s << " ms  f " << std::setprecision(4) << p.objective << "  sep "
         << p.min_separation << " m  viol " << std::scientific << std::setprecision(1) << p.max_violation
         << "  r_prim " << p.primal_residual << "  r_dual " << p.dual_residual << '\n';
    std::cerr << line.str() << std::flush;
    return ObserverAction::Continue;
  };
}

int run_solve(const ProblemSource& source, const SolveOptions& o) {
  const std::string spec = o.spec();  // usage errors before any work
  require_writable(o.json_out, "--json");
  require_writable(o.qps_out, "--export-qp");
  const SqpSettings settings = outer_settings(o, spec);
  const bool admm_spec = backend_info(parse_backend_spec(spec).solver).kind == BackendKind::Admm;
  Solver solver(spec, settings);
  const Problem problem = source.load();
  solver.setup(problem);
  if (o.progress) solver.set_observer(progress_printer());
  if (solver.threads() < solver.requested_threads() && !o.quiet)
    std::cerr << "warning: " << solver.requested_threads() << " threads requested, running " << solver.threads()
              << " (cores: " << std::thread::hardware_concurrency() << ", agents: " << problem.num_agents() << ")\n";
  const SqpResult result = solver.solve();
  if (!o.quiet)
    for (const Diagnostic& w : result.warnings) std::cerr << "warning: " << w.to_string() << '\n';
  if (!o.quiet && o.show_history) std::cout << history_table(result);
  if (!o.quiet) std::cout << result_summary(problem, result);
  if (!o.quiet && admm_spec)
    std::cout << "threads:          " << solver.threads()
              << (solver.requested_threads() == 0 ? " (threads=0: the cores free at setup)\n" : "\n");
  if (!o.json_out.empty()) write_text(o.json_out, result_to_json(problem, result, !o.no_trajectories));
  if (!o.qps_out.empty()) {
    // The QP convexified around the returned trajectory (around the reference if none).
    const Trajectory& point = result.trajectory.empty() ? reference_trajectory(problem) : result.trajectory;
    write_qps_file(build_centralized_qp(problem, linearize_pairs(problem, point)), o.qps_out);
  }
  return is_solved(result.status) ? kSolved : kSolveFailed;
}

struct MpcOptions {
  MpcSettings mpc;
  std::string seed = "0";
  bool history = false;
  bool no_tail_replan = false;
  void add_to(CLI::App& cmd) {
    cmd.add_option("--steps", mpc.steps, "control steps (default 30)")->check(integer_in<int>(1, 1000000));
    cmd.add_option("--disturbance", mpc.disturbance,
                   "std dev of the plant's additive state noise per step (default 0)")
        ->check(CLI::Range(0.0, 1e6));
    cmd.add_option("--disturbance-seed", seed, "seed of the disturbance (default 0)")
        ->check(integer_in<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max()));
    cmd.add_option("--first-time-limit", mpc.first_solve_time_limit_s,
                   "time limit of the first, cold solve, s (default inf: plan before moving); --time-limit "
                   "bounds every later step's solve")
        ->check(CLI::PositiveNumber);
    cmd.add_option("--safety-margin", mpc.safety_margin,
                   "plan the pairs at d_safe + this, m (the spec's collision_margin), judge the plant at d_safe "
                   "(default 0)")
        ->check(CLI::Range(0.0, 1e6));
    cmd.add_option("--model-mismatch", mpc.model_mismatch,
                   "the plant's input gains B·(1 + δ), δ uniform in ±this per agent, seeded (default 0)")
        ->check(CLI::Range(0.0, 0.99));
    cmd.add_option("--admm-budget", mpc.admm_iteration_budget,
                   "the real-time iteration: at most this many ADMM iterations per step after the first (default 0: "
                   "none); a plan that passes the checks is followed")
        ->check(integer_in<int>(0, std::numeric_limits<int>::max()));
    cmd.add_flag("--no-tail-replan", no_tail_replan,
                 "warm-start each step from the shifted plan as it is (default: free tails re-planned, "
                 "mpc/warm_start.hpp)");
    cmd.add_flag("--steps-table", history, "print one line per control step");
  }
};

std::string step_line(const MpcStepRecord& s) {
  std::ostringstream o;
  o << "step " << s.step << ": " << to_string(s.status) << (s.fallback ? " (fallback)" : "") << ", "
    << 1e3 * s.step_time_s << " ms, " << s.outer_iterations << " outer / " << s.admm_iterations
    << " ADMM iterations, plant separation " << s.min_separation << " m (between samples " << s.between_min_separation
    << " m)" << (s.fallback ? " — " + s.message : std::string()) << '\n';
  return o.str();
}

int run_mpc(const ProblemSource& source, const SolveOptions& o, MpcOptions m) {
  const std::string spec = o.spec();
  require_writable(o.json_out, "--json");
  m.mpc.seed = *parse_unsigned<std::uint64_t>(m.seed, 0, std::numeric_limits<std::uint64_t>::max());
  m.mpc.replan_tails = !m.no_tail_replan;
  const MpcSimulation sim(spec, outer_settings(o, spec), m.mpc);
  const Problem problem = source.load();
  // --progress: each step on stderr as it ends (a live view); --steps-table: all at the end.
  MpcStepObserver live;
  if (o.progress)
    live = [](const MpcStepRecord& s) {
      std::cerr << step_line(s) << std::flush;
      return ObserverAction::Continue;
    };
  const MpcResult r = sim.run(problem, live);
  if (!o.quiet && m.history)
    for (const MpcStepRecord& s : r.steps) std::cout << step_line(s);
  if (!o.quiet) std::cout << mpc_summary_text(r);
  if (!o.json_out.empty()) write_text(o.json_out, mpc_result_to_json(problem, r));
  return r.summary.fallbacks == 0 && r.summary.collisions == 0 ? kSolved : kSolveFailed;
}

int run_scenario(const ProblemSource& source, const std::string& out) {
  require_writable(out, "--out");
  const Problem p = source.built_in();
  validate(p);
  write_scenario_file(p, out, source.family + "-" + std::to_string(source.agents) + "-seed" + source.seed);
  return kSolved;
}

void print_backend(const BackendInfo& info) {
  const BackendAvailability a = backend_availability(info.name);
  std::cout << info.name << " (" << to_string(info.kind) << (a.available ? "" : ", unavailable here") << "): "
            << info.description << '\n';
  if (!a.available) std::cout << "  cannot run here: " << a.reason << '\n';
  std::size_t width = 0;
  for (const BackendOption& o : info.options) width = std::max(width, o.key.size() + o.default_value.size() + 1);
  for (const BackendOption& o : info.options) {
    const std::string key_default = o.key + "=" + o.default_value;
    std::cout << "  " << key_default << std::string(width - key_default.size() + 2, ' ') << o.help << '\n';
  }
}

int run_solvers(const std::string& name) {
  if (!name.empty()) {
    print_backend(backend_info(name));
    return kSolved;
  }
  for (const BackendInfo& info : backend_infos()) print_backend(info);
  std::cout << "\nA spec is name:key=value:… (e.g. osqp:eps_abs=1e-5:polish=0); unlisted keys keep the default shown.\n";
  return kSolved;
}

// CLI11's own parse errors, help and version; every usage error exits 2 on one line.
int parse_or_exit(CLI::App& app, int argc, char** argv, bool& done) {
  done = true;
  // CLI11 2.1 ignores an empty argument at the end and loops for ever on one before others.
  for (int k = 1; k < argc; ++k)
    if (argv[k][0] == '\0') {
      std::cerr << "error: argument " << k << " is empty (see turboadmm --help)\n";
      return kInvalidInput;
    }
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string message = e.what();
    for (char& c : message) c = c == '\n' ? ' ' : c;
    std::cerr << "error: " << message << " (see turboadmm --help)\n";
    return kInvalidInput;
  }
  done = false;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"TurboADMM: collision-free trajectories for many agents (version " TURBOADMM_VERSION ")"};
  app.set_version_flag("--version", TURBOADMM_VERSION);  // prints the bare number (tests compare it)
  app.require_subcommand(1);

  ProblemSource solve_source;
  SolveOptions solve_options;
  auto* solve = app.add_subcommand("solve", "solve a scenario and print a summary");
  solve_source.add_to(*solve, /*with_file=*/true);
  solve_options.add_to(*solve);

  ProblemSource mpc_source;
  SolveOptions mpc_solve_options;
  MpcOptions mpc_options;
  auto* mpc = app.add_subcommand("mpc", "closed-loop MPC on the scenario's plant: a solve per control step, "
                                        "warm-started; prints the closed-loop summary");
  mpc_source.add_to(*mpc, /*with_file=*/true);
  mpc_solve_options.add_to(*mpc);
  mpc_options.add_to(*mpc);

  ProblemSource scenario_source;
  std::string scenario_out;
  auto* scenario = app.add_subcommand(
      "scenario", "write a built-in scenario (" + family_list() + ") as a JSON file");
  scenario_source.add_to(*scenario, /*with_file=*/false);
  scenario->add_option("--out,-o", scenario_out, "output file")->required();

  std::string solver_name;
  auto* solvers = app.add_subcommand("solvers", "list the QP solvers, their spec options and defaults");
  solvers->add_option("name", solver_name, "only this solver");

  bool done = false;
  if (const int code = parse_or_exit(app, argc, argv, done); done) return code;
  // Nothing escapes as an abort: every exception becomes a message and an exit code.
  try {
    if (*solve) return run_solve(solve_source, solve_options);
    if (*scenario) return run_scenario(scenario_source, scenario_out);
    if (*mpc) return run_mpc(mpc_source, mpc_solve_options, mpc_options);
    if (*solvers) return run_solvers(solver_name);
  } catch (const UsageError& e) {
    std::cerr << "error: " << e.what() << " (see turboadmm --help)\n";
    return kInvalidInput;
  } catch (const InvalidInputError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kInvalidInput;
  } catch (const SolverUnavailableError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kUnavailable;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory\n";
    return kInternalError;
  } catch (const std::exception& e) {
    std::cerr << "error: internal error: " << e.what() << '\n';
    return kInternalError;
  } catch (...) {
    std::cerr << "error: internal error (unknown exception)\n";
    return kInternalError;
  }
  return kSolved;
}
