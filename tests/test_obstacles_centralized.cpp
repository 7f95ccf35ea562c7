// Static obstacles in the centralized QP and the SQP loop: every centralized backend keeps the
// obstacle rows, and a solved trajectory keeps every agent its radius away from every obstacle,
// checked by this file's own distance code (not the library's). The obstacles are placed across
// the crossing's straight-line references, and the test shows that they matter: without them
// the solution goes through each one, with them some agent touches each one.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// An obstacle as this file knows it, for its own distances: a circle, an axis-aligned box or a
// convex polygon (vertices counter-clockwise).
struct Shape {
  ObstacleShape kind;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0.0;
  Eigen::Vector2d lower = Eigen::Vector2d::Zero(), upper = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> vertices;
};

double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d e = b - a;
  const double s = std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
  return (p - (a + s * e)).norm();
}

// Signed: outside the Euclidean distance, inside minus the distance to the boundary.
double hand_distance(const Shape& s, const Eigen::Vector2d& p) {
  switch (s.kind) {
    case ObstacleShape::Sphere: return (p - s.centre).norm() - s.radius;
    case ObstacleShape::Box: {
      const Eigen::Vector2d q = p.cwiseMax(s.lower).cwiseMin(s.upper);
      if ((p - q).norm() > 0) return (p - q).norm();
      return -std::min((p - s.lower).minCoeff(), (s.upper - p).minCoeff());
    }
    case ObstacleShape::Polytope: {
      bool inside = true;
      double edge = kInf;
      const std::size_t n = s.vertices.size();
      for (std::size_t k = 0; k < n; ++k) {
        const Eigen::Vector2d a = s.vertices[k], b = s.vertices[(k + 1) % n];
        const Eigen::Vector2d e = b - a, w = p - a;
        inside = inside && e.x() * w.y() - e.y() * w.x() >= 0;  // left of every ccw edge
        edge = std::min(edge, segment_distance(p, a, b));
      }
      return inside ? -edge : edge;
    }
  }
  return NAN;
}

Obstacle to_obstacle(const Shape& s) {
  switch (s.kind) {
    case ObstacleShape::Sphere: return Obstacle::sphere(s.centre, s.radius);
    case ObstacleShape::Box: return Obstacle::box(s.lower, s.upper);
    case ObstacleShape::Polytope: break;
  }
  const int n = static_cast<int>(s.vertices.size());
  Matrix A(n, 2);
  Vector b(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d e = s.vertices[(k + 1) % n] - s.vertices[k];
    A.row(k) = Eigen::Vector2d(e.y(), -e.x()).transpose();  // outward for a ccw polygon
    b[k] = A.row(k).dot(s.vertices[k]);
  }
  return Obstacle::polytope(A, b);
}

// Crossing-4: agents 0 and 2 trade ends of the x axis, 1 and 3 of the y axis, all at ~0.9 m/s
// (dt = 1 s, T = 20), radius 1 (d_safe / 2). A circle and a hexagon sit across the x-axis
// references, a box and a triangle across the y-axis ones, each a little off the line so that the
// reference crosses it off its centre.
std::vector<Shape> shapes() {
  std::vector<Shape> out;
  Shape circle{ObstacleShape::Sphere};
  circle.centre = {4.5, 0.4};
  circle.radius = 1.0;
  out.push_back(circle);
  Shape box{ObstacleShape::Box};
  box.lower = {-0.5, 4.0};
  box.upper = {1.1, 5.2};
  out.push_back(box);
  Shape hexagon{ObstacleShape::Polytope};
  for (int k = 0; k < 6; ++k)
    hexagon.vertices.push_back(Eigen::Vector2d(-4.5, -0.35) + 1.1 * Eigen::Vector2d(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3)));
  out.push_back(hexagon);
  Shape triangle{ObstacleShape::Polytope};
  triangle.vertices = {{-0.6, -5.6}, {1.0, -5.0}, {-0.2, -3.9}};
  out.push_back(triangle);
  return out;
}

Problem with_obstacles(Problem p) {
  for (const Shape& s : shapes()) p.obstacles.push_back(to_obstacle(s));
  return p;
}

Problem crossing_with_obstacles() { return with_obstacles(make_crossing(4, 0)); }

// Per obstacle, min over agents and steps t = 1..T of (distance − r_i), by hand.
std::vector<double> clearance_per_obstacle(const Problem& p, const Trajectory& traj) {
  const std::vector<Shape> all = shapes();
  std::vector<double> least(all.size(), kInf);
  for (std::size_t o = 0; o < all.size(); ++o)
    for (int i = 0; i < p.num_agents(); ++i)
      for (int t = 1; t <= p.horizon; ++t) {
        const Eigen::Vector2d at = p.agents[i].C * traj.states[i].col(t);
        least[o] = std::min(least[o], hand_distance(all[o], at) - p.radius(i));
      }
  return least;
}

SqpResult solve_with(const std::string& spec, const Problem& p, SqpSettings settings = {}) {
  Solver solver(spec, settings);
  solver.setup(p);
  return solver.solve();
}

bool unavailable(const std::string& spec) { return !backend_availability(spec).available; }

TEST(ObstacleScene, TheHandDistancesAreTheLibrarys) {
  // The two codes agree where both are exact, so the checks below judge the solvers, not the
  // distance code.
  const Problem p = crossing_with_obstacles();
  const std::vector<Shape> all = shapes();
  for (std::size_t o = 0; o < all.size(); ++o)
    for (double x = -7; x <= 7; x += 0.37)
      for (double y = -7; y <= 7; y += 0.41) {
        const Eigen::Vector2d at(x, y);
        EXPECT_NEAR(hand_distance(all[o], at), obstacle_distance(p.obstacles[o], at), 1e-9) << o << ": " << x << ", " << y;
      }
}

TEST(ObstacleScene, WithoutTheObstaclesTheSolutionGoesThroughEachOne) {
  const SqpResult free = solve_with("osqp", make_crossing(4, 0));
  ASSERT_EQ(free.status, Status::Solved) << free.message;
  const std::vector<double> least = clearance_per_obstacle(crossing_with_obstacles(), free.trajectory);
  for (std::size_t o = 0; o < least.size(); ++o) EXPECT_LT(least[o], -0.5) << "obstacle " << o << " is not in the way";
}

TEST(ObstacleQp, OneHardRowPerPlannedRowWithTheLinearizationsNormal) {
  const Problem p = crossing_with_obstacles();
  validate(p);
  const Linearization lin = test::first_linearization(p);  // elastic pair rows (μ = 100 in the loop)
  Linearization elastic = lin;
  elastic.elastic_weight = 100.0;
  for (const Linearization& l : {lin, elastic}) {
    CentralizedQpBuilder builder(p, 0.25);
    const SparseQP& qp = builder.update(l);
    const QpLayout& layout = builder.layout();
    int planned = 0;
    for (const ObstacleRows& rows : l.obstacle_rows) planned += rows.size();
    ASSERT_GT(planned, 0);
    EXPECT_EQ(layout.num_obstacle_rows(), planned);
    EXPECT_EQ(qp.num_rows(), layout.num_dynamics_rows() + layout.num_pair_rows() + planned);
    // Slacks for the pair rows only: the obstacle rows stay hard in the elastic form.
    EXPECT_EQ(qp.num_variables(), layout.num_agent_variables() + (l.is_elastic() ? layout.num_pair_rows() : 0));
    const Matrix A(qp.A);
    for (int i = 0; i < p.num_agents(); ++i) {
      const ObstacleRows& rows = l.obstacle_rows[i];
      for (int k = 0; k < rows.size(); ++k) {
        const int row = layout.obstacle_row(i, k), x = layout.state_index(i, rows.step[k]);
        Vector expected = Vector::Zero(qp.num_variables());
        expected.segment(x, 2) = rows.normals.col(k);  // C = [I 0]: the position entries
        EXPECT_EQ(Vector(A.row(row).transpose()), expected) << "agent " << i << " row " << k;
        EXPECT_DOUBLE_EQ(qp.row_lower(row), rows.offsets[k] + 0.25);  // the collision margin too
        EXPECT_EQ(qp.row_upper(row), kInf);
        EXPECT_NEAR(rows.normals.col(k).norm(), 1.0, 1e-12);
      }
    }
  }
}

TEST(ObstacleQp, ALinearizationWithoutTheRowsIsRejectedNotDropped) {
  const Problem p = crossing_with_obstacles();
  Linearization lin = test::first_linearization(p);
  lin.obstacle_rows.clear();
  CentralizedQpBuilder builder(p);
  test::expect_invalid([&] { builder.update(lin); }, "linearization.obstacle_rows", "0 agents' rows for 4");
  lin = test::first_linearization(p);
  lin.obstacle_rows[2].step.back() -= 1;  // a row at another step
  test::expect_invalid([&] { builder.update(lin); }, "linearization.obstacle_rows", "agent 2");
}

class ObstacleBackend : public ::testing::TestWithParam<const char*> {};

// The whole SQP loop: solved, and every agent keeps its radius from every obstacle at every step
// (by hand), each obstacle touched by some agent (dropped rows would put agents through them).
TEST_P(ObstacleBackend, SolvedTrajectoriesKeepEveryAgentClearOfEveryObstacle) {
  const std::string spec = GetParam();
  if (unavailable(spec)) GTEST_SKIP() << spec << ": " << backend_availability(spec).reason;
  const Problem p = crossing_with_obstacles();
  const SqpResult r = solve_with(spec, p);
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  const std::vector<double> least = clearance_per_obstacle(p, r.trajectory);
  for (std::size_t o = 0; o < least.size(); ++o) {
    EXPECT_GE(least[o], -1e-6) << "obstacle " << o;
    EXPECT_LT(least[o], 1e-3) << "obstacle " << o << " is never touched: the test tests nothing";
  }
  EXPECT_GE(r.min_separation.clearance(), -1e-6);
  EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-6);
  EXPECT_LE(bound_violation(p, r.trajectory), 1e-6);
  // The loop's own measures agree, and the first QP was linearized inside the obstacles.
  ASSERT_FALSE(r.history.empty());
  EXPECT_LT(r.history.front().linearization_clearance, -0.5);
  EXPECT_NEAR(r.history.back().min_obstacle_clearance, *std::min_element(least.begin(), least.end()), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Centralized, ObstacleBackend,
                         ::testing::Values("osqp", "hpipm", "proxqp", "piqp", "qpoases", "mosek"));

// One convexified QP (linearized at a point clear of the obstacles, so with active obstacle rows
// and a feasible QP), solved by every centralized backend: one optimum (qpOASES's, an active-set
// solution exact to rounding), KKT of the centralized QP, the same obstacle-row multipliers.
TEST(ObstacleQp, EveryBackendFindsTheSameOptimumOfOneQp) {
  const Problem p = crossing_with_obstacles();
  const SqpResult solved = solve_with("piqp", p);
  ASSERT_EQ(solved.status, Status::Solved) << solved.message;
  const Trajectory& point = solved.trajectory;
  const Linearization lin = linearize_pairs(p, point);
  const SparseQP qp = build_centralized_qp(p, lin);
  const QpLayout layout(p);
  auto reference = make_backend("qpoases");
  reference->setup(p);
  const QpSolveResult a = reference->solve(lin, point);
  ASSERT_EQ(a.info.status, Status::Solved) << a.info.solver_status;
  test::expect_kkt(qp, a);
  // Not vacuous: some obstacle row is active with a multiplier.
  const Vector obstacle_duals = a.row_duals.tail(layout.num_obstacle_rows());
  EXPECT_GT(obstacle_duals.cwiseAbs().maxCoeff(), 1e-2);
  // PIQP at its defaults (eps_abs 1e-8) stops 3e-6 above this optimum (8e-8 relative), 2.3e-3
  // off in one input where the cost is flat (R = 0.1; measured): tightened, it joins the others.
  const std::pair<const char*, double> backends[] = {
      {"osqp", 1e-5}, {"hpipm", 1e-5}, {"proxqp", 1e-5}, {"mosek", 1e-5}, {"piqp:eps_abs=1e-10:eps_rel=1e-11", 3e-5}};
  for (const auto& [spec, tolerance] : backends) {
    if (unavailable(parse_backend_spec(spec).solver)) continue;
    auto backend = make_backend(spec);
    backend->setup(p);
    const QpSolveResult b = backend->solve(lin, point);
    ASSERT_EQ(b.info.status, Status::Solved) << spec << ": " << b.info.solver_status;
    EXPECT_NEAR(b.info.objective, a.info.objective, 1e-5 * std::abs(a.info.objective)) << spec;
    ASSERT_EQ(b.primal.size(), a.primal.size()) << spec;
    Eigen::Index worst = 0;
    EXPECT_LT((b.primal - a.primal).cwiseAbs().maxCoeff(&worst), tolerance) << spec << " at " << qp.var_names[worst];
    ASSERT_EQ(b.row_duals.size(), qp.num_rows()) << spec;
    test::expect_kkt(qp, b);
    EXPECT_LT((b.row_duals.tail(layout.num_obstacle_rows()) - obstacle_duals).cwiseAbs().maxCoeff(),
              1e-3 * std::max(1.0, obstacle_duals.cwiseAbs().maxCoeff()))
        << spec;
  }
}

// Radii: each agent keeps its own radius from the obstacles; the big one touches one, and a
// small one passes closer than the default radius (d_safe / 2 = 1 m), so radii are what is used.
TEST(ObstacleSqp, AgentsWithRadiiKeepTheirOwnRadiusFromTheObstacles) {
  Problem p = crossing_with_obstacles();
  const double radii[] = {0.4, 1.4, 0.7, 0.5};
  for (int i = 0; i < 4; ++i) p.agents[i].radius = radii[i];
  for (const char* spec : {"osqp", "hpipm"}) {
    const SqpResult r = solve_with(spec, p);
    ASSERT_EQ(r.status, Status::Solved) << spec << ": " << r.message;
    const std::vector<Shape> all = shapes();
    double big_touch = kInf, small_closest = kInf;
    for (int i = 0; i < 4; ++i)
      for (int t = 1; t <= p.horizon; ++t)
        for (const Shape& s : all) {
          const double d = hand_distance(s, p.agents[i].C * r.trajectory.states[i].col(t));
          EXPECT_GE(d, radii[i] - 1e-6) << spec << ": agent " << i << " step " << t;
          if (i == 1) big_touch = std::min(big_touch, d - radii[i]);
          if (radii[i] < 1.0) small_closest = std::min(small_closest, d);
        }
    EXPECT_LT(big_touch, 1e-3) << spec << ": agent 1 (radius 1.4) never touches an obstacle";
    EXPECT_LT(small_closest, 0.9) << spec << ": no small agent used its smaller radius";
  }
}

}  // namespace
}  // namespace turboadmm
