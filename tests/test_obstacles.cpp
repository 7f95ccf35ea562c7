// Obstacle geometry (problem/obstacle.hpp) on closed-form cases, the linearizing half-space's
// promise (every point of it keeps r from the obstacle), validation messages, and which rows
// plan_obstacle_rows keeps. Distances are checked against numbers worked out by hand or against
// this file's own polygon routine, never against the library's other functions.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::expect_invalid;
constexpr double kInf = std::numeric_limits<double>::infinity();

Vector vec(std::initializer_list<double> v) {
  Vector out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index k = 0;
  for (double x : v) out[k++] = x;
  return out;
}

// The polytope of a convex polygon given counter-clockwise: one face per edge, outward normal
// (dy, −dx) scaled by `scale` (the library must not care about the normals' length).
Obstacle polygon(const std::vector<Eigen::Vector2d>& ccw, double scale = 1.0) {
  const int n = static_cast<int>(ccw.size());
  Matrix A(n, 2);
  Vector b(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d e = ccw[(k + 1) % n] - ccw[k];
    A.row(k) = scale * Eigen::Vector2d(e.y(), -e.x()).transpose();
    b[k] = A.row(k).dot(ccw[k]);
  }
  return Obstacle::polytope(A, b);
}

std::vector<Eigen::Vector2d> hexagon(const Eigen::Vector2d& centre, double radius) {
  std::vector<Eigen::Vector2d> v;
  for (int k = 0; k < 6; ++k) v.push_back(centre + radius * Eigen::Vector2d(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3)));
  return v;
}

// This file's own distance from p to a convex polygon outside it: the nearest edge segment.
double polygon_distance_outside(const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
  double best = kInf;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const Eigen::Vector2d a = v[k], e = v[(k + 1) % v.size()] - a;
    const double s = std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (p - (a + s * e)).norm());
  }
  return best;
}

bool inside_polygon(const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
  for (std::size_t k = 0; k < v.size(); ++k) {
    const Eigen::Vector2d e = v[(k + 1) % v.size()] - v[k], w = p - v[k];
    if (e.x() * w.y() - e.y() * w.x() < 0) return false;  // right of a ccw edge
  }
  return true;
}

const std::vector<Eigen::Vector2d> kTriangle = {{0, 0}, {4, 0}, {0, 3}};

TEST(ObstacleGeometry, SphereSignedDistanceNormalAndOffset) {
  const Obstacle o = Obstacle::sphere(vec({1, 2}), 1.5);
  const ObstacleProximity out = obstacle_proximity(o, vec({4, 6}));  // 5 m from the centre
  EXPECT_NEAR(out.distance, 3.5, 1e-15);
  EXPECT_NEAR((out.normal - vec({0.6, 0.8})).norm(), 0.0, 1e-15);
  EXPECT_NEAR(out.offset, 0.6 * 1 + 0.8 * 2 + 1.5, 1e-15);  // n·c + R: the tangent plane
  EXPECT_NEAR(obstacle_distance(o, vec({1.5, 2})), -1.0, 1e-15);  // inside: minus the depth
  // The centre: deterministic, the first axis.
  const ObstacleProximity centre = obstacle_proximity(o, vec({1, 2}));
  EXPECT_DOUBLE_EQ(centre.distance, -1.5);
  EXPECT_EQ(centre.normal, vec({1, 0}));
}

TEST(ObstacleGeometry, BoxOutsideAFaceAtACornerAndInside) {
  const Obstacle o = Obstacle::box(vec({-1, -2}), vec({3, 1}));
  EXPECT_NEAR(obstacle_distance(o, vec({5, 0})), 2.0, 1e-15);  // beside the face x = 3
  // Past the corner (3, 1) by (3, 4): the Euclidean distance to the corner, its direction.
  const ObstacleProximity corner = obstacle_proximity(o, vec({6, 5}));
  EXPECT_NEAR(corner.distance, 5.0, 1e-14);
  EXPECT_NEAR((corner.normal - vec({0.6, 0.8})).norm(), 0.0, 1e-15);
  EXPECT_NEAR(corner.offset, 0.6 * 3 + 0.8 * 1, 1e-14);  // the box's extent along n: at the corner
  // Inside, 0.25 from the face y = 1: the normal points away from the box's middle (1, −0.5),
  // the offset is the box's extent along it, reached at the corner (−1, 1).
  const ObstacleProximity inside = obstacle_proximity(o, vec({0, 0.75}));
  EXPECT_DOUBLE_EQ(inside.distance, -0.25);
  const Vector radial = vec({-1, 1.25}).normalized();
  EXPECT_NEAR((inside.normal - radial).norm(), 0.0, 1e-15);
  EXPECT_NEAR(inside.offset, radial[0] * -1 + radial[1] * 1, 1e-14);  // at the corner (−1, 1)
  // 3-D corner: √(1 + 4 + 4) = 3.
  const Obstacle cube = Obstacle::box(vec({0, 0, 0}), vec({1, 1, 1}));
  EXPECT_NEAR(obstacle_distance(cube, vec({2, -2, 3})), 3.0, 1e-14);
}

TEST(ObstacleGeometry, PolytopeSignedDistanceOnATriangle) {
  const Obstacle o = polygon(kTriangle, 3.0);
  // Beside the hypotenuse 3x + 4y = 12: (12 + 12 − 12) / 5, foot (2.56, 1.08) on the segment.
  const ObstacleProximity edge = obstacle_proximity(o, vec({4, 3}));
  EXPECT_NEAR(edge.distance, 2.4, 1e-12);
  EXPECT_NEAR((edge.normal - vec({0.6, 0.8})).norm(), 0.0, 1e-12);
  EXPECT_NEAR(edge.offset, 12.0 / 5.0, 1e-12);
  // Past the vertex (4, 0): the distance to that vertex, not to either edge's line.
  EXPECT_NEAR(obstacle_distance(o, vec({5, -1})), std::sqrt(2.0), 1e-12);
  // Inside, 0.5 from the edge x = 0 (1 from y = 0, 1.3 from the hypotenuse); the normal away from
  // the vertices' mean (4/3, 1), the extent along it (the edge x = 0).
  const ObstacleProximity inside = obstacle_proximity(o, vec({0.5, 1}));
  EXPECT_NEAR(inside.distance, -0.5, 1e-12);
  EXPECT_NEAR((inside.normal - vec({-1, 0})).norm(), 0.0, 1e-12);
  EXPECT_NEAR(inside.offset, 0.0, 1e-12);
  // A cube as a polytope: a corner in 3-D.
  Matrix A(6, 3);
  A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  const Obstacle cube = Obstacle::polytope(2.0 * A, 2.0 * Vector::Ones(6));  // |p_k| ≤ 1
  EXPECT_NEAR(obstacle_distance(cube, vec({2, 3, -3})), 3.0, 1e-12);
  EXPECT_NEAR(obstacle_distance(cube, vec({0.2, 0.5, -0.1})), -0.5, 1e-12);
}

TEST(ObstacleGeometry, PolytopeDistanceAgreesWithTheNearestEdgeEverywhereOutside) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  for (const auto& shape : {kTriangle, hexagon({1, -1}, 2.0)}) {
    const Obstacle o = polygon(shape, 0.7);
    int outside = 0;
    for (int k = 0; k < 2000; ++k) {
      const Eigen::Vector2d p(u(rng), u(rng));
      if (inside_polygon(shape, p)) {
        EXPECT_LE(obstacle_distance(o, p), 1e-12);
        continue;
      }
      ++outside;
      EXPECT_NEAR(obstacle_distance(o, p), polygon_distance_outside(shape, p), 1e-10) << p.transpose();
    }
    EXPECT_GT(outside, 1000);
  }
}

// The half-space promise: every p with nᵀp ≥ offset + r is ≥ r from the obstacle, for half-spaces
// built at points outside, inside and on the boundary; tight (equality) at an outside point.
TEST(ObstacleGeometry, EveryPointOfTheHalfSpaceKeepsItsDistance) {
  Matrix tetra(4, 3);
  tetra << -1, 0, 0, 0, -1, 0, 0, 0, -1, 1, 1, 1;
  const std::vector<Obstacle> shapes = {
      Obstacle::sphere(vec({0.5, -1}), 1.2),  Obstacle::box(vec({-1, 0}), vec({2, 0.5})), polygon(kTriangle, 2.0),
      polygon(hexagon({-1, 1}, 1.5)),         Obstacle::sphere(vec({0, 1, 2}), 0.8),
      Obstacle::box(vec({0, 0, 0}), vec({1, 2, 3})), Obstacle::polytope(tetra, vec({0, 0, 0, 2}))};
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-5.0, 5.0), radius(0.0, 2.0);
  for (const Obstacle& o : shapes) {
    const int d = o.dim();
    for (int k = 0; k < 300; ++k) {
      Vector at(d), p(d);
      for (int c = 0; c < d; ++c) at[c] = 0.3 * u(rng), p[c] = u(rng);  // linearized near, often inside
      const ObstacleProximity h = obstacle_proximity(o, at);
      ASSERT_NEAR(h.normal.norm(), 1.0, 1e-12);
      if (h.distance > 0) EXPECT_NEAR(h.normal.dot(at), h.offset + h.distance, 1e-9);  // tangent
      const double r = radius(rng);
      const double shortfall = h.offset + r - h.normal.dot(p);
      if (shortfall > 0) p += shortfall * h.normal;  // onto the half-space's boundary
      EXPECT_GE(obstacle_distance(o, p), r - 1e-12) << to_string(o.shape) << " at " << at.transpose();
    }
  }
}

TEST(ObstacleGeometry, VerticesBoundsAndBoundedness) {
  const Matrix V = obstacle_vertices(polygon(kTriangle));
  ASSERT_EQ(V.cols(), 3);
  for (const Eigen::Vector2d& v : kTriangle) EXPECT_LT((V.colwise() - Vector(v)).colwise().norm().minCoeff(), 1e-12);
  EXPECT_EQ(obstacle_vertices(polygon(hexagon({0, 0}, 1))).cols(), 6);
  EXPECT_EQ(obstacle_vertices(Obstacle::box(vec({0, 0, 0}), vec({1, 1, 1}))).cols(), 8);
  const Matrix bounds = obstacle_bounds(polygon(kTriangle));
  EXPECT_LT((bounds - (Matrix(2, 2) << 0, 4, 0, 3).finished()).cwiseAbs().maxCoeff(), 1e-12);
  // x ≤ 0 and x ≥ 1: empty, no vertex.
  Matrix A(4, 2);
  A << 1, 0, -1, 0, 0, 1, 0, -1;
  EXPECT_EQ(polytope_vertices(A, vec({0, -1, 1, 1})).cols(), 0);
  EXPECT_TRUE(polytope_is_bounded(A));
  // A wedge opening towards +x (y ≤ x, −y ≤ x, with a redundant x ≥ −1): a vertex, no bound.
  Matrix wedge(3, 2);
  wedge << -1, 1, -1, -1, -1, 0;
  EXPECT_EQ(polytope_vertices(wedge, vec({0, 0, 1})).cols(), 1);
  EXPECT_FALSE(polytope_is_bounded(wedge));
}

// Two 2-D double integrators at rest at (−5, 0) and (5, 0), references staying there.
Problem two_resting_agents() {
  Problem p;
  p.horizon = 10;
  p.d_safe = 1.0;
  for (double x : {-5.0, 5.0}) {
    AgentModel a = test::double_integrator_2d(1.0);
    a.Q = Matrix::Identity(4, 4);
    a.Q_T = a.Q;
    a.R = Matrix::Identity(2, 2);
    a.x_min = Vector::Constant(4, -kInf);
    a.x_max = Vector::Constant(4, kInf);
    a.u_min = Vector::Constant(2, -1);
    a.u_max = Vector::Constant(2, 1);
    a.x0 = vec({x, 0, 0, 0});
    a.reference = a.x0.replicate(1, p.horizon + 1);
    p.agents.push_back(a);
  }
  p.pairs = all_pairs(2);
  return p;
}

TEST(ObstacleValidation, NamesTheObstacleFieldAndTheProblem) {
  Problem p = two_resting_agents();
  EXPECT_NO_THROW(validate(p));
  p.obstacles = {Obstacle::sphere(vec({0, 0, 0}), 1.0)};
  expect_invalid([&] { validate(p); }, "obstacles[0].center", "expected 2 entries");
  p.obstacles = {Obstacle::sphere(vec({0, 0}), NAN)};
  expect_invalid([&] { validate(p); }, "obstacles[0].radius", "finite and > 0");
  p.obstacles = {Obstacle::sphere(vec({0, 0}), 1.0), Obstacle::box(vec({0, NAN}), vec({1, 1}))};
  expect_invalid([&] { validate(p); }, "obstacles[1].lower", "finite");
  p.obstacles = {Obstacle::box(vec({0, 0}), vec({1, 0}))};
  expect_invalid([&] { validate(p); }, "obstacles[0].upper", "must exceed");
  Matrix A(4, 2);
  A << 1, 0, -1, 0, 0, 1, 0, -1;
  p.obstacles = {Obstacle::polytope(A, vec({0, -1, 1, 1}))};
  expect_invalid([&] { validate(p); }, "obstacles[0].offsets", "empty");
  Matrix wedge(3, 2);
  wedge << -1, 1, -1, -1, -1, 0;
  p.obstacles = {Obstacle::polytope(wedge, vec({0, 0, 1}))};
  expect_invalid([&] { validate(p); }, "obstacles[0].normals", "unbounded");
  p.obstacles = {Obstacle::polytope(A.topRows(2), vec({1, 1}))};
  expect_invalid([&] { validate(p); }, "obstacles[0].normals", "needs 3 to 32 faces");
  p.obstacles = {Obstacle::polytope(Matrix::Zero(3, 3), Vector::Ones(3))};
  expect_invalid([&] { validate(p); }, "obstacles[0].normals", "2 entries");
  Matrix triangle = polygon(kTriangle).normals;
  triangle(1, 0) = NAN;
  p.obstacles = {Obstacle::polytope(triangle, polygon(kTriangle).offsets)};
  expect_invalid([&] { validate(p); }, "obstacles[0].normals", "finite");
}

TEST(ObstacleValidation, AStartInsideOrWithinItsRadiusIsInfeasible) {
  Problem p = two_resting_agents();
  p.obstacles = {Obstacle::box(vec({4, -1}), vec({6, 1}), "crate")};  // agent 1 starts at its centre
  expect_invalid([&] { validate(p); }, "agents[1].x0", "starts inside obstacle 0 ('crate')");
  p.obstacles = {Obstacle::sphere(vec({-5, 1.2}), 1.0)};  // 0.2 from agent 0, whose radius is 0.5
  expect_invalid([&] { validate(p); }, "agents[0].x0", "closer than its radius 0.5");
  p.obstacles = {Obstacle::sphere(vec({-5, 1.6}), 1.0)};  // 0.6: clear
  EXPECT_NO_THROW(validate(p));
  // A control step that moves agent 0's start into it.
  ProblemParameters q;
  q.x0 = {vec({-5, 1.4, 0, 0}), p.agents[1].x0};
  expect_invalid([&] { apply_parameters(p, q); }, "parameters.x0[0]", "infeasible start");
}

TEST(ObstaclePlan, UnboundedBoxesPlanEveryObstacleAndStep) {
  Problem p = two_resting_agents();
  for (AgentModel& a : p.agents) a.u_min.setConstant(-kInf), a.u_max.setConstant(kInf);
  p.obstacles = {Obstacle::sphere(vec({0, 30}), 1.0), Obstacle::box(vec({100, 100}), vec({101, 101}))};
  validate(p);
  const std::vector<ObstacleRows> plan = plan_obstacle_rows(p);
  ASSERT_EQ(plan.size(), 2u);
  for (const ObstacleRows& rows : plan) {
    ASSERT_EQ(rows.size(), 2 * p.horizon);
    for (int t = 1; t <= p.horizon; ++t)
      for (int o = 0; o < 2; ++o)
        EXPECT_EQ(std::count_if(rows.step.begin(), rows.step.end(),
                                [&, k = 0](int s) mutable { return s == t && rows.obstacle[k++] == o; }),
                  1)
            << "obstacle " << o << " step " << t;
    EXPECT_EQ(rows.normals.rows(), 2);
    EXPECT_EQ(rows.normals.cols(), rows.size());
  }
  p.obstacles.clear();
  EXPECT_TRUE(plan_obstacle_rows(p).empty());
}

// Agent 0 from rest at (−5, 0) with |v| ≤ 1, |a| ≤ 1 reaches x ≤ −4.5 + (t − 1) at step t (and
// gets there: full throttle); a sphere at (5, 0) of radius 1 with the agent's radius 0.5 can act
// once −4.5 + (t − 1) ≥ 5 − 1 − 0.5, i.e. from t = 9. Interval reachability is coarser (it
// bounds each step's move by |v| + ½|a| = 1.5 m: rows from t = 7), but no coarser than that.
// Agent 1 starts 9 m right of the sphere with |v| ≤ 0.1; a second sphere is 25 m behind agent 0.
TEST(ObstaclePlan, RowsLeftOutOnlyWhereReachabilityProvesThemIdle) {
  Problem p = two_resting_agents();
  p.agents[1].x0 = vec({14, 0, 0, 0});
  p.agents[1].reference = p.agents[1].x0.replicate(1, p.horizon + 1);
  for (AgentModel& a : p.agents) {
    a.x_min.tail(2).setConstant(-1.0);
    a.x_max.tail(2).setConstant(1.0);
  }
  p.agents[1].x_min.tail(2).setConstant(-0.1);
  p.agents[1].x_max.tail(2).setConstant(0.1);  // moves ≤ 1 m in 10 steps
  p.obstacles = {Obstacle::sphere(vec({5, 0}), 1.0), Obstacle::sphere(vec({-30, 0}), 1.0)};
  validate(p);
  const std::vector<ObstacleRows> plan = plan_obstacle_rows(p);
  ASSERT_EQ(plan.size(), 2u);
  std::vector<int> steps_of_first;
  for (int k = 0; k < plan[0].size(); ++k) {
    EXPECT_NE(plan[0].obstacle[k], 1) << "agent 0 can never come near the sphere at x = −30 (|v| ≤ 1)";
    if (plan[0].obstacle[k] == 0) steps_of_first.push_back(plan[0].step[k]);
  }
  // Every step the agent can touch it keeps its row (soundness); the first six cannot.
  for (int t = 9; t <= p.horizon; ++t)
    EXPECT_NE(std::find(steps_of_first.begin(), steps_of_first.end(), t), steps_of_first.end()) << t;
  for (int t = 1; t <= 6; ++t)
    EXPECT_EQ(std::find(steps_of_first.begin(), steps_of_first.end(), t), steps_of_first.end()) << t;
  // The witness of step 9: full throttle, then coasting at 1 m/s, ends exactly r from the sphere.
  std::vector<Matrix> inputs = {Matrix::Zero(2, p.horizon), Matrix::Zero(2, p.horizon)};
  inputs[0](0, 0) = 1.0;
  const Trajectory full = rollout(p, inputs);
  EXPECT_NEAR(obstacle_distance(p.obstacles[0], p.agents[0].C * full.states[0].col(9)), 0.5, 1e-12);
  // Agent 1 (9 m away, ≤ 1 m of travel) has no rows at all.
  EXPECT_EQ(plan[1].size(), 0);
}

TEST(ObstacleGeometry, SupportIsTheLargestExtentAlongADirection) {
  const Obstacle box = Obstacle::box(vec({-1, -2}), vec({3, 1}));
  EXPECT_DOUBLE_EQ(obstacle_support(box, vec({2, -1})), 2 * 3 + 2);   // the corner (3, −2)
  EXPECT_DOUBLE_EQ(obstacle_support(Obstacle::sphere(vec({1, 1}), 2), vec({0, -3})), -3 + 6);
  EXPECT_NEAR(obstacle_support(polygon(kTriangle), vec({1, 1})), 4.0, 1e-12);  // the vertex (4, 0)
  // Every point of {nᵀp ≥ support + r} keeps r, whatever the (unit) direction.
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Obstacle& o : {box, polygon(hexagon({1, 0}, 1.5)), Obstacle::sphere(vec({0, 2}), 0.5)})
    for (int k = 0; k < 200; ++k) {
      const Vector n = vec({u(rng), u(rng)}).normalized(), along = vec({-n[1], n[0]});
      const Vector p = (obstacle_support(o, n) + 0.7) * n + 10.0 * u(rng) * along;
      EXPECT_GE(obstacle_distance(o, p), 0.7 - 1e-12);
    }
}

// One agent whose straight reference (x = 0.1, 0.9 m/s downwards) runs through a box, from rest,
// with the crossing's boxes (|v| ≤ 2, |a| ≤ 1).
Problem through_a_box() {
  Problem p;
  p.horizon = 20;
  p.d_safe = 2.0;
  AgentModel a = test::double_integrator_2d(1.0);
  a.Q = Vector(vec({1, 1, 0.1, 0.1})).asDiagonal();
  a.Q_T = 10 * a.Q;
  a.R = 0.1 * Matrix::Identity(2, 2);
  a.x_max = vec({12, 12, 2, 2});
  a.x_min = -a.x_max;
  a.u_max = Vector::Constant(2, 1.0);
  a.u_min = -a.u_max;
  a.x0 = vec({0.1, 9, 0, 0});
  a.reference.resize(4, p.horizon + 1);
  for (int t = 0; t <= p.horizon; ++t) a.reference.col(t) = vec({0.1, 9 - 0.9 * t, 0, t == 0 ? 0.0 : -0.9});
  p.agents = {a};
  p.obstacles = {Obstacle::box(vec({-0.5, 4.0}), vec({1.1, 5.2}))};
  return p;
}

// The reference's step inside the box (step 5: y = 4.5) passes on the reference's side of the
// box's middle x = 0.3 (x ≤ −0.5 − 1), at any linearization; the steps just outside keep the
// closest point's normal (step 4, 0.2 m above: y ≥ 6.2; step 6, 0.4 m below: y ≤ 3), except at
// the first linearization, where every step within r = 1 of the box passes beside it too.
TEST(ObstaclePassingSide, AReferenceThroughAnObstaclePassesBesideIt) {
  const Problem p = through_a_box();
  validate(p);
  const auto row = [](const ObstacleRows& rows, int t) {
    const auto k = std::find(rows.step.begin(), rows.step.end(), t) - rows.step.begin();
    return std::make_pair(Vector(rows.normals.col(k)), rows.offsets[k]);
  };
  const auto expect_row = [](const std::pair<Vector, double>& got, const Vector& normal, double offset) {
    EXPECT_NEAR((got.first - normal).norm(), 0, 1e-12) << got.first.transpose();
    EXPECT_NEAR(got.second, offset, 1e-12);
  };
  const ObstacleRows plain = linearize_pairs(p, reference_trajectory(p)).obstacle_rows[0];
  expect_row(row(plain, 4), vec({0, 1}), 5.2 + 1.0);
  expect_row(row(plain, 5), vec({-1, 0}), 0.5 + 1.0);
  expect_row(row(plain, 6), vec({0, -1}), -4.0 + 1.0);
  const ObstacleRows first = test::first_linearization(p).obstacle_rows[0];
  for (int t : {4, 5, 6}) expect_row(row(first, t), vec({-1, 0}), 0.5 + 1.0);
  expect_row(row(first, 3), row(plain, 3).first, row(plain, 3).second);  // 1.1 m above: clear
  expect_row(row(first, 7), row(plain, 7).first, row(plain, 7).second);
  // The loop solves it, passing on that side.
  Solver solver("piqp");
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_GE(min_obstacle_clearance(p, r.trajectory).clearance, -1e-6);
  EXPECT_LT(r.trajectory.states[0].row(0).minCoeff(), -1.5 + 1e-6);
}

}  // namespace
}  // namespace turboadmm
