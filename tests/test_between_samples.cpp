// Sub-sample constraints (SqpSettings::between_samples, docs/design.md §8.3): the two-row pair
// step is the exact (clipped) projection, the interval normals are the chords' closest points,
// and a solve with the option keeps d_safe along the motion between the samples — checked
// with a finer evaluation than the solver's own — where the same solve without it does not.
#include <random>

#include "test_helpers.hpp"
#include "turboadmm/backends/admm/consensus.hpp"

namespace turboadmm {
namespace {

Vector unit(std::mt19937& rng, int dp) {
  std::normal_distribution<double> g;
  Vector v(dp);
  for (int k = 0; k < dp; ++k) v[k] = g(rng);
  return v.normalized();
}

// (ρ/2)‖(a, b) − (a0, b0)‖² + μ Σ max(0, d − nᵀ(a − b)), the pair step's objective (ρ = 1).
double step_objective(const Vector& a, const Vector& b, const Vector& a0, const Vector& b0, const Vector& n1,
                      const Vector* n2, double d, double mu) {
  double f = 0.5 * ((a - a0).squaredNorm() + (b - b0).squaredNorm());
  f += mu * std::max(0.0, d - n1.dot(a - b));
  if (n2) f += mu * std::max(0.0, d - n2->dot(a - b));
  return f;
}

TEST(IntervalRows, TheTwoRowStepIsTheExactMinimizer) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 400; ++trial) {
    const int dp = 2 + trial % 2;
    const Vector n1 = unit(rng, dp), n2 = unit(rng, dp);
    const double d = 2.0, mu = trial % 3 == 0 ? kHardPairSet : 0.3 + std::abs(g(rng));
    Vector a0(dp), b0(dp);
    for (int k = 0; k < dp; ++k) a0[k] = 1.5 * g(rng), b0[k] = 1.5 * g(rng);
    Vector a = a0, b = b0;
    const double left = project_two_half_spaces(dp, n1.data(), n2.data(), d, mu, a.data(), b.data());
    EXPECT_NEAR(((a + b) - (a0 + b0)).norm(), 0.0, 1e-12);  // the midpoint stays
    EXPECT_NEAR(left, std::max(d - n1.dot(a - b), d - n2.dot(a - b)), 1e-9);
    if (!std::isfinite(mu)) {  // hard: feasible, and no feasible point nearer (checked on random ones)
      ASSERT_GE(n1.dot(a - b), d - 1e-9) << trial;
      ASSERT_GE(n2.dot(a - b), d - 1e-9) << trial;
      for (int k = 0; k < 200; ++k) {
        Vector pa = a, pb = b;
        for (int j = 0; j < dp; ++j) pa[j] += 0.05 * g(rng), pb[j] += 0.05 * g(rng);
        if (n1.dot(pa - pb) >= d && n2.dot(pa - pb) >= d)
          EXPECT_GE((pa - a0).squaredNorm() + (pb - b0).squaredNorm() + 1e-12,
                    (a - a0).squaredNorm() + (b - b0).squaredNorm()) << trial;
      }
    } else {  // elastic: no nearby point has a lower objective (it is convex: a global minimum)
      const double f = step_objective(a, b, a0, b0, n1, &n2, d, mu);
      for (int k = 0; k < 200; ++k) {
        Vector pa = a, pb = b;
        for (int j = 0; j < dp; ++j) pa[j] += 0.02 * g(rng), pb[j] += 0.02 * g(rng);
        EXPECT_GE(step_objective(pa, pb, a0, b0, n1, &n2, d, mu) + 1e-12, f) << trial;
      }
    }
  }
}

TEST(IntervalRows, OneRowIsTheHalfSpaceProjection) {
  const Vector n = (Vector(2) << 0.6, 0.8).finished();
  for (const double mu : {kHardPairSet, 0.2}) {
    Vector a = (Vector(2) << 0.1, 0.2).finished(), b = (Vector(2) << -0.3, 0.4).finished();
    Vector a2 = a, b2 = b;
    project_two_half_spaces(2, n.data(), nullptr, 2.0, mu, a.data(), b.data());
    project_half_space(n, 2.0, a2, b2, mu);
    EXPECT_NEAR((a - a2).norm() + (b - b2).norm(), 0.0, 1e-15);
  }
}

TEST(IntervalRows, NormalsAreTheChordsClosestPoints) {
  const Problem p = make_crossing(2, 0);
  const Trajectory ref = reference_trajectory(p);
  Linearization lin = linearize_pairs(p, ref);
  add_interval_rows(p, ref, lin);
  ASSERT_TRUE(lin.has_intervals());
  EXPECT_NEAR(lin.interval_margin, 2.0 * std::sqrt(2.0) / 8.0, 1e-12);  // dt = 1, |u|∞ ≤ 1 per axis
  const Matrix r = p.agents[0].C * ref.states[0] - p.agents[1].C * ref.states[1];
  for (int k = 0; k < p.horizon; ++k) {
    const Vector c = closest_chord_point(r.col(k), r.col(k + 1));
    const Vector n = lin.interval_normals[0].col(k);
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);
    // Both chord ends lie at or beyond the closest point along n: the chord is in the half-space.
    EXPECT_GE(n.dot(r.col(k)), c.norm() - 1e-9);
    EXPECT_GE(n.dot(r.col(k + 1)), c.norm() - 1e-9);
  }
  Problem other = p;
  other.agents[1].B *= 1.5;  // not a double integrator
  test::expect_invalid([&] { between_sample_margin(other); }, "agents[1]", "double-integrator agents");
}

// The same crossing solved with and without the option: without, the plans cut corners between
// the samples (below d_safe); with, they keep d_safe there, by a finer check than the solver's.
TEST(BetweenSamplesSolve, KeepsDSafeBetweenTheSamples) {
  for (const int n : {6, 10}) {
    const Problem p = make_crossing(n, 1);
    const SqpResult plain = solve(p, "turbo");
    ASSERT_EQ(plain.status, Status::Solved) << plain.message;
    SqpSettings s;
    s.between_samples = true;
    const SqpResult r = solve(p, "turbo", s);
    ASSERT_EQ(r.status, Status::Solved) << n << ": " << r.message;
    const double between = min_separation_between_samples(p, r.trajectory, 200).closest.distance;
    EXPECT_GE(between, p.d_safe - 1e-6) << n;
    EXPECT_LT(min_separation_between_samples(p, plain.trajectory, 200).closest.distance, p.d_safe - 1e-3) << n;
    EXPECT_GE(r.min_separation.distance, p.d_safe - 1e-6);
  }
}

TEST(BetweenSamplesSolve, TheSqpLoopAndOtherModelsAreRefused) {
  SqpSettings s;
  s.between_samples = true;
  s.outer = OuterLoop::Sqp;
  const Problem p = make_crossing(3, 0);
  const SqpResult sqp = solve(p, "turbo", s);
  EXPECT_EQ(sqp.status, Status::InvalidInput);
  EXPECT_NE(sqp.message.find("sqp.between_samples"), std::string::npos) << sqp.message;
  s.outer = OuterLoop::Auto;
  Problem other = p;
  other.agents[0].B *= 1.1;
  const SqpResult r = solve(other, "turbo", s);
  EXPECT_EQ(r.status, Status::InvalidInput);
  EXPECT_NE(r.message.find("double-integrator"), std::string::npos) << r.message;
  Solver solver("turbo", s);
  solver.setup(p);
  SqpSettings off = s;
  off.between_samples = false;
  test::expect_invalid([&] { solver.update_settings(off); }, "settings.between_samples", "fixed at setup");
}

// Closed loop with the option: no collision at or between the samples (crossing-14 cuts corners
// in 11 of 30 steps without it).
TEST(BetweenSamplesMpc, CrossingFourteenClosedLoopKeepsDSafeBetweenSamples) {
  SqpSettings s;
  s.between_samples = true;
  MpcSettings m;
  m.steps = 30;
  const Problem p = make_crossing(14, 0);
  const MpcResult r = MpcSimulation("turbo", s, m).run(p);
  EXPECT_EQ(r.summary.fallbacks, 0);
  EXPECT_EQ(r.summary.collisions, 0);
  EXPECT_EQ(r.summary.collisions_between, 0);
  EXPECT_GE(min_separation_between_samples(p, r.executed, 200).closest.distance, p.d_safe - 1e-6);
  EXPECT_EQ(r.summary.goals_reached, 14);
}

}  // namespace
}  // namespace turboadmm
