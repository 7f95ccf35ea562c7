// "Solved" is a promise: a solved trajectory passes the problem's own checks, recomputed here
// from the problem. Also the ill-conditioning warnings and the resource check.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "test_helpers.hpp"
#include "turboadmm/turboadmm.hpp"

namespace turboadmm {
namespace {

// 3-D double integrator, x = (p, v), u = a.
AgentModel double_integrator_3d(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, int horizon, double dt) {
  AgentModel a;
  a.A = Matrix::Identity(6, 6);
  a.A.topRightCorner(3, 3) = dt * Matrix::Identity(3, 3);
  a.B = Matrix::Zero(6, 3);
  a.B.topRows(3) = 0.5 * dt * dt * Matrix::Identity(3, 3);
  a.B.bottomRows(3) = dt * Matrix::Identity(3, 3);
  a.C = Matrix::Zero(3, 6);
  a.C.leftCols(3) = Matrix::Identity(3, 3);
  a.Q = Vector((Vector(6) << 1, 1, 1, 0.1, 0.1, 0.1).finished()).asDiagonal();
  a.Q_T = 10.0 * a.Q;
  a.R = 0.1 * Matrix::Identity(3, 3);
  a.x_max = (Vector(6) << 10, 10, 10, 2, 2, 2).finished();
  a.x_min = -a.x_max;
  a.u_max = Vector::Constant(3, 1.0);
  a.u_min = -a.u_max;
  a.x0 = Vector::Zero(6);
  a.x0.head(3) = start;
  a.reference = Matrix(6, horizon + 1);
  for (int t = 0; t <= horizon; ++t) {
    a.reference.col(t).head(3) = start + (goal - start) * (double(t) / horizon);
    a.reference.col(t).tail(3) = (goal - start) / (horizon * dt);
  }
  return a;
}

Problem crossing_3d(int horizon = 20) {
  Problem p;
  p.horizon = horizon;
  p.d_safe = 1.0;
  const Eigen::Vector3d starts[] = {{-4, 0, 0}, {4, 0.1, 0}, {0, -4, 0.2}};
  for (const auto& s : starts) p.agents.push_back(double_integrator_3d(s, -s, horizon, 0.5));
  p.pairs = all_pairs(3);
  return p;
}

// The independent check: the trajectory.hpp measures against the settings' tolerances,
// scaled by the problem's largest bound and dynamics term (looser than the solver's own
// entrywise gate, so it can only fail where the gate let something through).
void expect_passes_checks(const Problem& p, const SqpResult& r, const SqpSettings& s) {
  ASSERT_FALSE(r.trajectory.empty());
  EXPECT_GE(min_separation(p, r.trajectory).distance, p.d_safe - s.collision_tolerance);
  double bound_scale = 1.0, term_scale = 1.0;
  for (int i = 0; i < p.num_agents(); ++i) {
    const AgentModel& a = p.agents[i];
    for (const Vector* v : {&a.x_min, &a.x_max, &a.u_min, &a.u_max})
      for (Eigen::Index k = 0; k < v->size(); ++k)
        if (std::isfinite((*v)(k))) bound_scale = std::max(bound_scale, std::abs((*v)(k)));
    for (int t = 0; t < p.horizon; ++t)
      term_scale = std::max({term_scale, (a.A * r.trajectory.states[i].col(t)).cwiseAbs().maxCoeff(),
                             (a.B * r.trajectory.inputs[i].col(t)).cwiseAbs().maxCoeff()});
  }
  EXPECT_LE(bound_violation(p, r.trajectory), s.bound_tolerance * bound_scale);
  EXPECT_LE(dynamics_residual(p, r.trajectory), s.dynamics_tolerance * term_scale);
}

bool has_warning(const std::vector<Diagnostic>& warnings, const std::string& field, const std::string& text) {
  return std::any_of(warnings.begin(), warnings.end(), [&](const Diagnostic& d) {
    return d.field == field && d.message.find(text) != std::string::npos;
  });
}

TEST(SolutionGate, WellPosedThreeDimensionalCrossingIsSolvedAndChecked) {
  const Problem p = crossing_3d();
  for (const char* backend : {"osqp", "turbo"}) {
    SqpSolver solver(make_backend(backend));
    solver.setup(p);
    const SqpResult r = solver.solve();
    EXPECT_EQ(r.status, Status::Solved) << backend << ": " << r.message;
    expect_passes_checks(p, r, solver.settings());
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front().to_string();
  }
}

// The issue's case: one entry of 1e23 in an agent's A was "solved" with bound violation
// 3e-2. Whatever each backend makes of it, a Solved status must pass the checks, and the
// data is flagged.
TEST(SolutionGate, HugeEntryInAIsWarnedAndNeverFalselySolved) {
  for (const auto& [row, col] : {std::pair{0, 3}, std::pair{2, 5}, std::pair{5, 5}, std::pair{3, 0}}) {
    Problem p = crossing_3d();
    p.agents[1].A(row, col) = 1e23;
    for (const char* backend : {"osqp", "turbo", "piqp"}) {
      SqpSolver solver(make_backend(backend));
      SqpResult r;
      try {
        solver.setup(p);
        r = solver.solve();
      } catch (const InvalidInputError&) {
        continue;  // a backend may refuse the data outright (turbo's Riccati check): not "solved"
      }
      EXPECT_TRUE(has_warning(r.warnings, "agents[1].A", "entries span 2.00e+23")) << backend;  // 1e23 / dt
      if (r.status == Status::Solved) expect_passes_checks(p, r, solver.settings());
      if (r.status == Status::Inaccurate)
        EXPECT_NE(r.message.find("fails the problem's checks"), std::string::npos) << r.message;
    }
  }
}

// A loose QP solver and an SQP loop that accepts any objective change and a 0.2 m collision
// shortfall: the loop "converges" at once, the gate sees what the QP left.
TEST(SolutionGate, ViolationsAboveToleranceMakeInaccurateWithWhatAndWhere) {
  const Problem p = make_crossing(6, 0);
  SqpSettings settings;
  settings.objective_tolerance = 1e9;
  settings.collision_tolerance = 0.2;
  settings.bound_tolerance = 1e-9;  // beyond what OSQP at eps 1 keeps
  SqpSolver solver(make_backend("osqp:eps_abs=1:eps_rel=0:polish=0:check_termination=1"), settings);
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_FALSE(r.trajectory.empty());
  if (bound_violation(p, r.trajectory) > 1e-6) {
    EXPECT_EQ(r.status, Status::Inaccurate) << r.message;
    EXPECT_NE(r.message.find("bound violation"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("agent "), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("step "), std::string::npos) << r.message;
  } else {
    ADD_FAILURE() << "test premise: OSQP at eps 1 left no bound violation (" << r.message << ")";
  }
  // The same trajectory with the default tolerances is measured, never merely trusted.
  EXPECT_NE(r.status, Status::Solved);
}

TEST(SolutionGate, NewToleranceSettingsAreValidated) {
  SqpSettings s;
  s.bound_tolerance = 0.0;
  test::expect_invalid([&] { s.validate(); }, "sqp.bound_tolerance", "> 0");
  s = {};
  s.dynamics_tolerance = std::numeric_limits<double>::quiet_NaN();
  test::expect_invalid([&] { s.validate(); }, "sqp.dynamics_tolerance", "> 0");
  s = {};
  s.memory_limit_bytes = -1;
  test::expect_invalid([&] { s.validate(); }, "sqp.memory_limit_bytes", ">= 0");
}

// ---- diagnostics --------------------------------------------------------------------

TEST(Diagnostics, CrossingHasNone) { EXPECT_TRUE(diagnose(make_crossing(4, 0)).empty()); }

TEST(Diagnostics, RepeatedRowOfCIsRankDeficient) {
  Problem p = make_crossing(2, 0);
  for (AgentModel& a : p.agents) a.C.row(1) = a.C.row(0);  // both rows measure x
  p.agents[0].x0(0) = -9.0;  // keep the starts d_safe apart along x
  p.agents[1].x0(0) = 9.0;
  validate(p);  // valid: distances are merely measured in one dimension
  const auto warnings = diagnose(p);
  EXPECT_TRUE(has_warning(warnings, "agents[0].C", "rank 1 < 2 rows"));
  EXPECT_TRUE(has_warning(warnings, "agents[1].C", "rank 1 < 2 rows"));
}

TEST(Diagnostics, IllConditionedRIsWarned) {
  Problem p = make_crossing(2, 0);
  p.agents[1].R(0, 0) = 100.0;  // condition number 1e11, still positive definite
  p.agents[1].R(1, 1) = 1e-9;
  validate(p);
  const auto warnings = diagnose(p);
  EXPECT_TRUE(has_warning(warnings, "agents[1].R", "condition number 1.00e+11"));
  EXPECT_FALSE(has_warning(warnings, "agents[0].R", ""));
}

TEST(Diagnostics, WarningsReachTheResultJsonAndSummary) {
  Problem p = make_crossing(2, 0);
  p.agents[0].A(0, 2) = 1e13;
  SqpSettings settings;
  settings.max_iterations = 1;
  SqpSolver solver(make_backend("osqp"), settings);
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_TRUE(has_warning(r.warnings, "agents[0].A", "entries span"));
  EXPECT_NE(result_to_json(p, r, false).find("\"field\": \"agents[0].A\""), std::string::npos);
  EXPECT_NE(result_summary(p, r).find("warning:          agents[0].A: entries span"), std::string::npos);
}

// ---- resource checks ----------------------------------------------------------------

TEST(ResourceCheck, ProblemAboveTheMemoryLimitIsRefusedInSetup) {
  const Problem p = make_crossing(3000, 0);  // 4.5 million pairs
  SqpSolver solver(make_backend("turbo"));
  test::expect_invalid([&] { solver.setup(p); }, "problem", "GiB, above the limit of 8 GiB");
  SqpSettings tight;
  tight.memory_limit_bytes = 1e5;
  SqpSolver small(make_backend("osqp"), tight);
  test::expect_invalid([&] { small.setup(make_crossing(4, 0)); }, "problem", "memory_limit_bytes");
  tight.memory_limit_bytes = 0;  // no limit
  SqpSolver unlimited(make_backend("osqp"), tight);
  EXPECT_NO_THROW(unlimited.setup(make_crossing(4, 0)));
}

TEST(ResourceCheck, AgentCountsBeyondTheMaximumAreRefusedBeforeAllocating) {
  test::expect_invalid([] { make_crossing(100000, 0); }, "num_agents", "at most 10000");
  test::expect_invalid([] { all_pairs(kMaxAgents + 1); }, "num_agents", "at most 10000");
  EXPECT_EQ(all_pairs(4).size(), 6u);
}

}  // namespace
}  // namespace turboadmm
