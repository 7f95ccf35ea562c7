// The backend registry and solver specs ("osqp:eps_abs=1e-5:…"): one table that names, lists,
// configures and builds every backend; parsing, errors that name the bad part, settings
// reaching the backend, and the centralized collision margin doing what it promises.
#include <set>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::expect_invalid;

TEST(BackendSpec, ParsesNameAndOptionsInOrder) {
  const BackendSpec s = parse_backend_spec("osqp:eps_abs=1e-5:polish=0");
  EXPECT_EQ(s.solver, "osqp");
  ASSERT_EQ(s.options.size(), 2u);
  EXPECT_EQ(s.options[0], std::make_pair(std::string("eps_abs"), std::string("1e-5")));
  EXPECT_EQ(s.options[1], std::make_pair(std::string("polish"), std::string("0")));
  EXPECT_TRUE(parse_backend_spec("piqp").options.empty());
  EXPECT_EQ(to_string(s), "osqp:eps_abs=1e-5:polish=0");
}

TEST(BackendSpec, MalformedSpecsNameTheirFault) {
  expect_invalid([] { parse_backend_spec(""); }, "solver", "empty solver name");
  expect_invalid([] { parse_backend_spec("osqp:eps_abs"); }, "solver osqp", "expected key=value, got 'eps_abs'");
  expect_invalid([] { parse_backend_spec("osqp:=3"); }, "solver osqp", "expected key=value");
  expect_invalid([] { make_backend("nope"); }, "solver", "unknown solver 'nope'");
  expect_invalid([] { make_backend("osqp:eps=1"); }, "solver osqp", "unknown option 'eps' (known: ");
  expect_invalid([] { make_backend("osqp:eps_abs=tiny"); }, "solver option eps_abs", "'tiny' is not a number");
  expect_invalid([] { make_backend("osqp:eps_abs= 1e-4"); }, "solver option eps_abs", "not a number");
  expect_invalid([] { make_backend("osqp:polish=maybe"); }, "solver option polish", "not a boolean");
  expect_invalid([] { make_backend("hpipm:max_iterations=1.5"); }, "solver option max_iterations", "not an integer");
  expect_invalid([] { make_backend("turbo:projection=round"); }, "solver option projection", "half-space, exact");
  expect_invalid([] { make_backend("osqp:eps_abs=1e-4:eps_abs=1e-5"); }, "solver osqp", "given twice");
}

// The "accepted nonsense": non-finite and overflowing values never reach a solver.
TEST(BackendSpec, NonFiniteAndOverflowingValuesAreRefused) {
  expect_invalid([] { make_backend("osqp:eps_abs=inf"); }, "solver option eps_abs", "not a finite number");
  expect_invalid([] { make_backend("osqp:eps_abs=nan"); }, "solver option eps_abs", "not a finite number");
  expect_invalid([] { make_backend("osqp:rho=1e400"); }, "solver option rho", "not a finite number");
  expect_invalid([] { make_backend("turbo:threads=99999999999999999999"); }, "solver option threads", "an integer in [");
  expect_invalid([] { make_backend("turbo:threads=4294967297"); }, "solver option threads", "an integer in [");
  expect_invalid([] { make_backend("osqp:max_iterations=-"); }, "solver option max_iterations", "not an integer");
  // Time limits are the one place where infinity means something ("none").
  auto admm = make_backend("turbo:time_limit_s=inf");
  EXPECT_TRUE(std::isinf(dynamic_cast<const AdmmBackend&>(*admm).settings().time_limit_s));
}

TEST(BackendSpec, ValuesOutOfRangeAreRejectedByTheSettings) {
  expect_invalid([] { make_backend("osqp:rho=-1"); }, "osqp.rho", "must be");
  expect_invalid([] { make_backend("osqp:collision_margin=-1e-3"); }, "osqp.collision_margin", ">= 0");
  expect_invalid([] { make_backend("proxqp:eps_abs=0"); }, "proxqp.eps_abs", "> 0");
  expect_invalid([] { make_backend("piqp:max_iterations=0"); }, "piqp.max_iterations", ">= 1");
  expect_invalid([] { make_backend("qpoases:max_variables=0"); }, "qpoases.max_variables", ">= 1");
  expect_invalid([] { make_backend("turbo:over_relaxation=2"); }, "admm.over_relaxation", "(0, 2)");
  expect_invalid([] { make_backend("hpipm:mode=fast"); }, "solver option mode", "one of speed_abs, speed, balance, robust");
}

TEST(BackendSpec, SettingsReachTheBackend) {
  auto osqp = make_backend("osqp:eps_abs=1e-5:eps_rel=0:polish=false:check_termination=5");
  const auto& o = dynamic_cast<const OsqpBackend&>(*osqp).settings();
  EXPECT_EQ(o.eps_abs, 1e-5);
  EXPECT_EQ(o.eps_rel, 0.0);
  EXPECT_FALSE(o.polish);
  EXPECT_EQ(o.check_termination, 5);
  EXPECT_EQ(o.rho, OsqpSettings{}.rho);  // untouched keys keep their defaults

  auto hpipm = make_backend("hpipm:mode=speed_abs:mu0=100:warm_start=1");
  const auto& h = dynamic_cast<const HpipmBackend&>(*hpipm).settings();
  EXPECT_EQ(h.mode, HpipmMode::SpeedAbs);
  EXPECT_EQ(h.mu0, 100.0);
  EXPECT_TRUE(h.warm_start);

  auto proxqp = make_backend("proxqp:eps_abs=1e-4:max_iterations=77");
  EXPECT_EQ(dynamic_cast<const ProxqpBackend&>(*proxqp).settings().eps_abs, 1e-4);
  EXPECT_EQ(dynamic_cast<const ProxqpBackend&>(*proxqp).settings().max_iterations, 77);
  auto piqp = make_backend("piqp:eps_rel=1e-7");
  EXPECT_EQ(dynamic_cast<const PiqpBackend&>(*piqp).settings().eps_rel, 1e-7);
  auto qpoases = make_backend("qpoases:max_working_set_changes=123");
  EXPECT_EQ(dynamic_cast<const QpoasesBackend&>(*qpoases).settings().max_working_set_changes, 123);

  AdmmSettings base;
  base.threads = 2;
  auto admm = make_backend("hotstart:rho=12.5:over_relaxation=1:qp.preset=reliable:qp.form=sparse", base);
  const auto& a = dynamic_cast<const AdmmBackend&>(*admm).settings();
  EXPECT_EQ(a.variant, AdmmVariant::Hotstart);
  EXPECT_EQ(a.rho, 12.5);
  EXPECT_EQ(a.over_relaxation, 1.0);
  EXPECT_EQ(a.qp.preset, QpoasesPreset::Reliable);
  EXPECT_EQ(a.qp.form, AgentQpForm::Sparse);
  EXPECT_EQ(a.threads, 2);  // from the settings passed in
}

TEST(BackendRegistry, AdmmSettingsAreNeverSilentlyIgnored) {
  expect_invalid([] { make_backend("osqp", AdmmSettings{}); }, "admm", "osqp is a centralized solver");
}

// Every registered backend builds with its defaults, reports its own name, and lists one
// option per settings field with the struct's default: the table is the one source.
TEST(BackendRegistry, EveryEntryBuildsAndDescribesItsDefaults) {
  std::set<std::string> names;
  for (const BackendInfo& info : backend_infos()) {
    EXPECT_TRUE(names.insert(info.name).second) << info.name << " registered twice";
    EXPECT_EQ(make_backend(info.name)->name(), info.name);
    EXPECT_FALSE(info.options.empty()) << info.name;
    EXPECT_FALSE(info.description.empty()) << info.name;
    for (const BackendOption& o : info.options) {
      EXPECT_FALSE(o.help.empty()) << info.name << ":" << o.key;
      // A spec that restates a default builds (mosek's empty library path is its default too).
      EXPECT_NO_THROW(make_backend(info.name + ":" + o.key + "=" + o.default_value)) << info.name << ":" << o.key;
    }
  }
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.end()).size(), backend_names().size());
  const auto& turbo = backend_info("turbo");
  EXPECT_EQ(turbo.kind, BackendKind::Admm);
  EXPECT_EQ(backend_info("osqp").kind, BackendKind::Centralized);
  const auto rho = std::find_if(turbo.options.begin(), turbo.options.end(), [](const BackendOption& o) { return o.key == "rho"; });
  ASSERT_NE(rho, turbo.options.end());
  EXPECT_EQ(std::stod(rho->default_value), AdmmSettings{}.rho);
  expect_invalid([] { backend_info("gurobi"); }, "solver", "known: turbo, hotstart, base, osqp");
  expect_invalid([] { backend_option_keys("gurobi"); }, "solver", "unknown solver");
}

TEST(BackendRegistry, AvailabilityIsReportedWithAReason) {
  for (const std::string& name : backend_names()) {
    const BackendAvailability a = backend_availability(name);
    if (name != "mosek") EXPECT_TRUE(a.available) << name;
    EXPECT_EQ(a.available, a.reason.empty()) << name << ": " << a.reason;
  }
}

TEST(BackendRegistry, OneCallSolveTakesASpec) {
  const Problem p = make_crossing(2, 0);
  const SqpResult r = solve(p, "osqp:eps_abs=1e-7:eps_rel=1e-7");
  EXPECT_TRUE(is_solved(r.status)) << r.message;
  const SqpResult bad = solve(p, "osqp:eps_abs=inf");
  EXPECT_EQ(bad.status, Status::InvalidInput);
  EXPECT_NE(bad.message.find("eps_abs"), std::string::npos) << bad.message;
}

TEST(CollisionMargin, RaisesThePairRowsOnly) {
  const Problem p = make_crossing(3, 0);
  CentralizedQpBuilder plain(p), raised(p, 0.25);
  const SparseQP& a = plain.update(test::first_linearization(p));
  const SparseQP& b = raised.update(test::first_linearization(p));
  const QpLayout& layout = plain.layout();
  for (int r = 0; r < a.num_rows(); ++r) {
    const double shift = r >= layout.num_dynamics_rows() ? 0.25 : 0.0;
    EXPECT_DOUBLE_EQ(b.row_lower(r), a.row_lower(r) + shift) << "row " << r;
  }
  expect_invalid([&] { CentralizedQpBuilder(p, -0.1); }, "collision_margin", ">= 0");
  expect_invalid([&] { CentralizedQpBuilder(p, NAN); }, "collision_margin", ">= 0");
}

// A loose OSQP with a margin of twice its tolerance still returns collision-free
// trajectories, close to the tight solve's objective.
TEST(CollisionMargin, LooseOsqpWithMarginKeepsDsafe) {
  const Problem p = make_crossing(4, 1);
  SqpSolver tight(make_backend("osqp"));
  tight.setup(p);
  const SqpResult ref = tight.solve();
  ASSERT_TRUE(is_solved(ref.status)) << to_string(ref.status);

  SqpSolver loose(make_backend("osqp:eps_abs=1e-4:eps_rel=0:polish=0:collision_margin=2e-4"));
  loose.setup(p);
  const SqpResult r = loose.solve();
  ASSERT_TRUE(is_solved(r.status)) << to_string(r.status);
  EXPECT_GE(r.min_separation.distance, p.d_safe - 1e-6);
  EXPECT_NEAR(r.objective, ref.objective, 1e-3 * std::abs(ref.objective));
  EXPECT_GE(r.objective, ref.objective - 1e-4 * std::abs(ref.objective));  // the margin only costs
}

}  // namespace
}  // namespace turboadmm
