// Solver specs ("osqp:eps_abs=1e-5:…"): parsing, errors that name the bad part, settings
// reaching the backend, and the centralized collision margin doing what it promises.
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
}

TEST(BackendSpec, MalformedSpecsNameTheirFault) {
  expect_invalid([] { parse_backend_spec(""); }, "solver", "empty solver name");
  expect_invalid([] { parse_backend_spec("osqp:eps_abs"); }, "solver osqp", "expected key=value, got 'eps_abs'");
  expect_invalid([] { parse_backend_spec("osqp:=3"); }, "solver osqp", "expected key=value");
  expect_invalid([] { make_backend_from_spec("nope"); }, "solver", "unknown solver 'nope'");
  expect_invalid([] { make_backend_from_spec("osqp:eps=1"); }, "solver osqp", "unknown option 'eps' (known: ");
  expect_invalid([] { make_backend_from_spec("osqp:eps_abs=tiny"); }, "solver option eps_abs", "'tiny' is not a number");
  expect_invalid([] { make_backend_from_spec("osqp:polish=maybe"); }, "solver option polish", "not a boolean");
  expect_invalid([] { make_backend_from_spec("hpipm:max_iterations=1.5"); }, "solver option max_iterations",
                 "not an integer");
  expect_invalid([] { make_backend_from_spec("piqp:eps_abs=1"); }, "solver piqp", "takes no options");
  expect_invalid([] { make_backend_from_spec("turbo:projection=round"); }, "solver option projection",
                 "half-space or exact");
}

TEST(BackendSpec, ValuesOutOfRangeAreRejectedByTheSettings) {
  expect_invalid([] { make_backend_from_spec("osqp:rho=-1"); }, "osqp.rho", "must be > 0");
  expect_invalid([] { make_backend_from_spec("osqp:collision_margin=-1e-3"); }, "osqp.collision_margin", ">= 0");
  expect_invalid([] { make_backend_from_spec("hpipm:mode=fast"); }, "hpipm.mode", "fast");
}

TEST(BackendSpec, SettingsReachTheBackend) {
  auto osqp = make_backend_from_spec("osqp:eps_abs=1e-5:eps_rel=0:polish=false:check_termination=5");
  const auto& o = dynamic_cast<const OsqpBackend&>(*osqp).settings();
  EXPECT_EQ(o.eps_abs, 1e-5);
  EXPECT_EQ(o.eps_rel, 0.0);
  EXPECT_FALSE(o.polish);
  EXPECT_EQ(o.check_termination, 5);
  EXPECT_EQ(o.rho, OsqpSettings{}.rho);  // untouched keys keep their defaults

  auto hpipm = make_backend_from_spec("hpipm:mode=speed_abs:mu0=100:warm_start=1");
  const auto& h = dynamic_cast<const HpipmBackend&>(*hpipm).settings();
  EXPECT_EQ(h.mode, HpipmMode::SpeedAbs);
  EXPECT_EQ(h.mu0, 100.0);
  EXPECT_TRUE(h.warm_start);

  AdmmSettings base;
  base.threads = 2;
  auto admm = make_backend_from_spec("hotstart:rho=12.5:over_relaxation=1", base);
  const auto& a = dynamic_cast<const AdmmBackend&>(*admm).settings();
  EXPECT_EQ(a.variant, AdmmVariant::Hotstart);
  EXPECT_EQ(a.rho, 12.5);
  EXPECT_EQ(a.over_relaxation, 1.0);
  EXPECT_EQ(a.threads, 2);  // from the defaults passed in
}

TEST(BackendSpec, OptionKeysAreListedPerSolver) {
  const auto keys = backend_option_keys("osqp");
  EXPECT_NE(std::find(keys.begin(), keys.end(), "collision_margin"), keys.end());
  EXPECT_TRUE(backend_option_keys("piqp").empty());
  EXPECT_FALSE(backend_option_keys("turbo").empty());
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
  SqpSolver tight(make_backend_from_spec("osqp"));
  tight.setup(p);
  const SqpResult ref = tight.solve();
  ASSERT_TRUE(is_solved(ref.status)) << to_string(ref.status);

  SqpSolver loose(make_backend_from_spec("osqp:eps_abs=1e-4:eps_rel=0:polish=0:collision_margin=2e-4"));
  loose.setup(p);
  const SqpResult r = loose.solve();
  ASSERT_TRUE(is_solved(r.status)) << to_string(r.status);
  EXPECT_GE(r.min_separation.distance, p.d_safe - 1e-6);
  EXPECT_NEAR(r.objective, ref.objective, 1e-3 * std::abs(ref.objective));
  EXPECT_GE(r.objective, ref.objective - 1e-4 * std::abs(ref.objective));  // the margin only costs
}

}  // namespace
}  // namespace turboadmm
