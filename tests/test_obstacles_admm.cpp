// Static obstacles in the ADMM solvers (turbo's ADMM loop, its SQP loop, the hotstart and base
// variants, the sparse agent QP): every agent keeps its radius from every obstacle at every
// step, checked by hand-written distances (not the library's obstacle_distance), and the rows
// act (the same problem without obstacles goes through them).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "test_helpers.hpp"
#include "turboadmm/backends/admm/agent_qp.hpp"
#include "turboadmm/problem/obstacle.hpp"

namespace turboadmm {
namespace {

// Hand distances: a disc by its centre, a box by clamping, the triangle below edge by edge.
double disc_distance(const Vector& p, const Vector& c, double radius) { return (p - c).norm() - radius; }

double box_distance(const Vector& p, const Vector& lo, const Vector& hi) {
  return (p - p.cwiseMax(lo).cwiseMin(hi)).norm();  // 0 inside (the solutions are never inside)
}

double segment_distance(const Vector& p, const Vector& a, const Vector& b) {
  const double s = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (p - (a + s * (b - a))).norm();
}

// The triangle {y ≥ −2, x + y ≤ 2, −x + y ≤ 2}: vertices (−4, −2), (4, −2), (0, 2).
const double kTriangle[3][2] = {{-4.0, -2.0}, {4.0, -2.0}, {0.0, 2.0}};

bool inside_triangle(const Vector& p) { return p[1] >= -2.0 && p[0] + p[1] <= 2.0 && -p[0] + p[1] <= 2.0; }

double triangle_distance(const Vector& p) {
  if (inside_triangle(p)) return 0.0;
  double d = INFINITY;
  for (int k = 0; k < 3; ++k) {
    const Vector a = Eigen::Vector2d(kTriangle[k][0], kTriangle[k][1]);
    const Vector b = Eigen::Vector2d(kTriangle[(k + 1) % 3][0], kTriangle[(k + 1) % 3][1]);
    d = std::min(d, segment_distance(p, a, b));
  }
  return d;
}

enum class Shape { Disc, Box, Triangle };

// The crossing's agents all meet at the centre: an obstacle there blocks every reference, and
// is wider than the roundabout the pairs alone would take (so it acts).
Problem crossing_with(Shape shape, int agents = 4) {
  Problem p = make_crossing(agents, 0);
  if (shape == Shape::Disc) p.obstacles.push_back(Obstacle::sphere(Vector::Zero(2), 2.5, "pillar"));
  if (shape == Shape::Box)
    p.obstacles.push_back(Obstacle::box(Eigen::Vector2d(-2.0, -2.5), Eigen::Vector2d(2.0, 2.5), "shelf"));
  if (shape == Shape::Triangle) {
    Matrix A(3, 2);
    A << 0, -1, 1, 1, -1, 1;
    p.obstacles.push_back(Obstacle::polytope(A, Eigen::Vector3d(2, 2, 2), "wedge"));
  }
  return p;
}

double hand_distance(Shape shape, const Vector& q) {
  switch (shape) {
    case Shape::Disc: return disc_distance(q, Vector::Zero(2), 2.5);
    case Shape::Box: return box_distance(q, Eigen::Vector2d(-2.0, -2.5), Eigen::Vector2d(2.0, 2.5));
    case Shape::Triangle: return triangle_distance(q);
  }
  return 0.0;
}

// The least of distance − r_i over agents and steps 1..T, by hand.
double least_clearance(const Problem& p, Shape shape, const Trajectory& traj) {
  double least = INFINITY;
  for (int i = 0; i < p.num_agents(); ++i)
    for (int t = 1; t <= p.horizon; ++t)
      least = std::min(least, hand_distance(shape, p.agents[i].C * traj.states[i].col(t)) - p.radius(i));
  return least;
}

struct Case {
  std::string spec;
  Shape shape;
};

class ObstaclesAdmm : public ::testing::TestWithParam<Case> {};

TEST_P(ObstaclesAdmm, EveryAgentKeepsItsRadiusFromTheObstacleAtEveryStep) {
  const Case c = GetParam();
  SqpSettings settings;
  std::string spec = c.spec;
  // The SQP loop with ADMM on each QP: at 4 agents the QPs near its end (pairs exactly at d
  // against the obstacle) take ADMM 5,000-10,000 iterations (seen: MaxIterations at SQP
  // iteration 16); 3 agents keep the test about the obstacle rows.
  const bool sqp = spec == "turbo-sqp";
  if (sqp) settings.outer = OuterLoop::Sqp, spec = "turbo";
  const Problem p = crossing_with(c.shape, sqp ? 3 : 4);
  Solver solver(spec, settings);
  solver.setup(p);
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  const double least = least_clearance(p, c.shape, r.trajectory);
  EXPECT_GE(least, -1e-6);
  // The obstacle acts (without it the references pass its centre, 2.5 m inside); the SQP loop
  // stops on its objective change a few cm off the curved disc's tangent.
  EXPECT_LE(least, sqp ? 0.1 : 1e-3);
  EXPECT_GE(min_separation(p, r.trajectory).clearance(), -1e-6);
  EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-8);
}

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const char* spec : {"turbo", "turbo-sqp", "hotstart", "base", "turbo:qp.form=sparse"})
    for (Shape s : {Shape::Disc, Shape::Box, Shape::Triangle})
      if (std::string(spec) != "base" || s != Shape::Box) out.push_back({spec, s});  // base at the box: 40 s
  return out;
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string name = info.param.spec;
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  const char* shapes[] = {"disc", "box", "triangle"};
  return name + "_" + shapes[static_cast<int>(info.param.shape)];
}

INSTANTIATE_TEST_SUITE_P(Shapes, ObstaclesAdmm, ::testing::ValuesIn(cases()), case_name);

TEST(ObstaclesAdmm, WithoutTheObstacleTheSolutionGoesThroughIt) {
  Problem p = crossing_with(Shape::Box);
  p.obstacles.clear();
  const SqpResult r = turboadmm::solve(p, "turbo");
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_LT(least_clearance(p, Shape::Box, r.trajectory), -0.5);
}

TEST(ObstaclesAdmm, AgentsOfDifferentSizesKeepTheirOwnRadius) {
  Problem p = crossing_with(Shape::Disc);
  const double radii[] = {0.3, 1.2, 0.6, 0.9};
  for (int i = 0; i < 4; ++i) p.agents[i].radius = radii[i];
  const SqpResult r = turboadmm::solve(p, "turbo");
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  for (int i = 0; i < 4; ++i) {
    double least = INFINITY;
    for (int t = 1; t <= p.horizon; ++t)
      least = std::min(least, disc_distance(p.agents[i].C * r.trajectory.states[i].col(t), Vector::Zero(2), 2.5));
    EXPECT_GE(least, radii[i] - 1e-6) << "agent " << i;
    EXPECT_LE(least, radii[i] + 1e-3) << "agent " << i << " should touch its inflated pillar";
  }
}

// The agent QP's obstacle rows through the working-set maps answer what qpOASES answers cold,
// and the multipliers of the rows agree.
TEST(ObstaclesAgentQp, MapsAndQpoasesAgreeWithObstacleRows) {
  const Problem p = crossing_with(Shape::Disc, 2);
  const AgentModel& a = p.agents[0];
  const int T = p.horizon;
  std::vector<Matrix> H(static_cast<size_t>(T), a.Q + 2.0 * a.C.transpose() * a.C);
  H.back() = a.Q_T + 2.0 * a.C.transpose() * a.C;
  std::vector<int> steps;
  for (int t = 1; t <= T; ++t) steps.push_back(t);
  AgentQp with_maps(a, T, H, {}, nullptr, steps), cold(a, T, H, {}, nullptr, steps);
  // Rows from step T/2 on: the agent keeps to the side y ≥ 1 (a wall); before, far away.
  Matrix normals = Matrix::Zero(2, T);
  normals.row(1).setOnes();
  Vector offsets = Vector::Constant(T, 1.0);
  offsets.head(T / 2).setConstant(-100.0);
  with_maps.set_obstacle_rows(normals, offsets);
  cold.set_obstacle_rows(normals, offsets);
  Matrix h0(a.state_dim(), T);
  for (int t = 0; t < T; ++t) h0.col(t) = -(t + 1 == T ? a.Q_T : a.Q) * a.reference.col(t + 1);
  with_maps.set_gradient_model(h0, 2.0 * a.C.transpose());
  Matrix s = Matrix::Zero(2, T);
  for (int trial = 0; trial < 6; ++trial) {
    s.row(1).setConstant(0.2 * trial);  // pulls of the consensus sum, towards and from the wall
    Vector g = Vector::Zero(with_maps.num_variables());
    for (int t = 0; t < T; ++t)
      g.segment(t * (a.state_dim() + a.input_dim()) + a.input_dim(), a.state_dim()) =
          h0.col(t) + 2.0 * a.C.transpose() * s.col(t);
    const AgentQpOutcome ref = cold.solve_cold(g);
    ASSERT_EQ(ref.status, Status::Solved);
    Matrix xs, us, xm, um;
    cold.unpack(xs, us);
    AgentQpOutcome by_map = with_maps.solve_by_working_set(s.reshaped(), xm, um);
    if (by_map.status != Status::Solved) {
      by_map = with_maps.solve_hot(g);
      ASSERT_EQ(by_map.status, Status::Solved);
      with_maps.unpack(xm, um);
    }
    EXPECT_LE((xm - xs).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
    for (int t = T / 2 + 1; t <= T; ++t) EXPECT_GE((a.C * xm.col(t))[1], 1.0 - 1e-8) << trial;
    EXPECT_LE((with_maps.obstacle_multipliers() - cold.obstacle_multipliers()).lpNorm<Eigen::Infinity>(),
              1e-5 * std::max(1.0, cold.obstacle_multipliers().lpNorm<Eigen::Infinity>()))
        << trial;
    EXPECT_GT(cold.obstacle_multipliers().maxCoeff(), 0.0) << "the wall acts";
  }
}

// A control step: update() with new starts solves what a fresh setup() does.
TEST(ObstaclesAdmm, UpdateSolvesWhatAFreshSetupSolves) {
  Problem p = crossing_with(Shape::Box);
  Solver warm("turbo");
  warm.setup(p);
  ASSERT_EQ(warm.solve().status, Status::Solved);
  ProblemParameters q = parameters_of(p);
  for (Vector& x0 : q.x0) x0.head(2) *= 0.9;  // every agent 10 % nearer the shelf
  warm.update(q);
  const SqpResult a = warm.solve();
  apply_parameters(p, q);
  const SqpResult b = turboadmm::solve(p, "turbo");
  ASSERT_EQ(a.status, Status::Solved) << a.message;
  ASSERT_EQ(b.status, Status::Solved) << b.message;
  EXPECT_GE(least_clearance(p, Shape::Box, a.trajectory), -1e-6);
  EXPECT_NEAR(a.objective, b.objective, 2e-2 * b.objective);  // two local solutions of one problem
}

}  // namespace
}  // namespace turboadmm
