// Linearization and its tie-break for coincident positions.
#include <cmath>
#include <limits>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

TEST(Linearization, NormalsAreUnitGapDirections) {
  const Problem p = make_crossing(4, 2);
  const Trajectory ref = reference_trajectory(p);
  const Linearization lin = linearize_pairs(p, ref);
  ASSERT_EQ(lin.normals.size(), p.pairs.size());
  for (std::size_t e = 0; e < p.pairs.size(); ++e) {
    const auto [i, j] = p.pairs[e];
    for (int t = 1; t <= p.horizon; ++t) {
      const Vector gap = p.agents[i].C * ref.states[i].col(t) - p.agents[j].C * ref.states[j].col(t);
      EXPECT_NEAR(lin.normals[e].col(t - 1).norm(), 1.0, 1e-12);
      EXPECT_NEAR(lin.normals[e].col(t - 1).dot(gap), gap.norm(), 1e-12);
    }
  }
}

TEST(Linearization, CoincidentReferencesGetFiniteDeterministicNormals) {
  // Unperturbed antipodal crossing: every reference passes the origin at t = T/2.
  CrossingOptions options;
  options.perturbation = 0.0;
  const Problem p = make_crossing(6, 0, options);
  const Trajectory ref = reference_trajectory(p);
  const int mid = p.horizon / 2;
  ASSERT_LT(ref.states[0].col(mid).head(2).norm(), 1e-12);

  const Linearization a = linearize_pairs(p, ref);
  const Linearization b = linearize_pairs(p, ref);
  EXPECT_EQ(a.tie_breaks, static_cast<int>(p.pairs.size()));
  for (std::size_t e = 0; e < p.pairs.size(); ++e) {
    EXPECT_TRUE(a.normals[e].allFinite());
    EXPECT_EQ(a.normals[e], b.normals[e]);
    const auto [i, j] = p.pairs[e];
    // Perpendicular to the relative reference velocity.
    const Vector v = p.agents[i].C * (ref.states[i].col(mid + 1) - ref.states[i].col(mid)) -
                     p.agents[j].C * (ref.states[j].col(mid + 1) - ref.states[j].col(mid));
    EXPECT_NEAR(a.normals[e].col(mid - 1).dot(v), 0.0, 1e-12);
    EXPECT_NEAR(a.normals[e].col(mid - 1).norm(), 1.0, 1e-12);
  }
}

TEST(Linearization, ParallelCoincidentAgentsFallBackToStartDirection) {
  // Two agents whose references coincide at t = 1 with zero relative velocity.
  Problem p = make_crossing(2, 0);
  Trajectory traj = reference_trajectory(p);
  traj.states[1] = traj.states[0];
  p.agents[1].reference = p.agents[0].reference;
  const Linearization lin = linearize_pairs(p, traj);
  EXPECT_EQ(lin.tie_breaks, p.horizon);
  const Vector start_dir = (p.agents[0].C * p.agents[0].x0 - p.agents[1].C * p.agents[1].x0).normalized();
  for (int t = 1; t <= p.horizon; ++t) EXPECT_NEAR((lin.normals[0].col(t - 1) - start_dir).norm(), 0.0, 1e-12);
}

TEST(Linearization, TieBreakDistanceWidensTheRule) {
  const Problem p = make_crossing(4, 3);
  const Trajectory ref = reference_trajectory(p);
  LinearizationOptions wide;
  wide.tie_break_distance = p.d_safe;
  const int exact = linearize_pairs(p, ref).tie_breaks;
  const int widened = linearize_pairs(p, ref, wide).tie_breaks;
  EXPECT_EQ(exact, 0);  // perturbed: nothing coincides exactly
  EXPECT_GT(widened, 0);
}

TEST(Linearization, FirstQpOfPerturbedCrossingIsFeasible) {
  // With the SQP's first-iteration rule the first QP can be solved; with raw gap
  // directions of colliding references it is infeasible (why the rule exists). Hard pair
  // rows: elastic ones make every QP feasible (test_elastic.cpp).
  const Problem p = make_crossing(6, 0);
  SqpSettings settings;
  settings.max_iterations = 1;
  settings.elastic_weight = settings.elastic_weight_max = std::numeric_limits<double>::infinity();
  SqpSolver solver(make_backend("osqp"), settings);
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.history.size(), 1u);
  EXPECT_EQ(r.history[0].qp.status, Status::Solved) << r.message;

  settings.reference_tie_break = 0.0;
  SqpSolver raw(make_backend("osqp"), settings);
  raw.setup(p);
  EXPECT_EQ(raw.solve().status, Status::PrimalInfeasible);

  settings.elastic_weight = 100.0;
  settings.elastic_weight_max = 1e6;
  SqpSolver elastic(make_backend("osqp"), settings);
  elastic.setup(p);
  const SqpResult r_elastic = elastic.solve();
  ASSERT_EQ(r_elastic.history.size(), 1u);
  EXPECT_EQ(r_elastic.history[0].qp.status, Status::Solved) << r_elastic.message;
}

}  // namespace
}  // namespace turboadmm
