// Scenario files with obstacles (format version 2): every shape reads to the obstacle it
// describes, the writer writes it back exactly, and errors say what is wrong in the file's
// terms with the line.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "scenario_text_helpers.hpp"
#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::expect_identical;
using test::line_of;
using test::parse_error_of;
using test::replaced;

// Two 2-D robots of radius 0.5 crossing a floor at y = 0 and y = 6; OBSTACLES is replaced.
const char* const kBase = R"({
  "format": "turboadmm-scenario",
  "version": 2,
  "horizon": 4,
  "dt": 0.5,
  "agent_defaults": {"dynamics": "double_integrator_2d", "radius": 0.5},
  "agents": [
    {"name": "a", "start": [-5, 0], "goal": [5, 0]},
    {"name": "b", "start": [-5, 6], "goal": [5, 6]}
  ],
  "obstacles": OBSTACLES
}
)";

std::string with_obstacles(const std::string& obstacles) { return replaced(kBase, "OBSTACLES", obstacles); }

Problem read_obstacles(const std::string& obstacles) { return read_scenario_json(with_obstacles(obstacles)); }

Vector v2(double x, double y) { return Eigen::Vector2d(x, y); }

TEST(ScenarioObstacles, EachShapeReadsToItsObstacle) {
  const Problem p = read_obstacles(R"([
    {"name": "pillar", "sphere": {"center": [0, 3], "radius": 1.5}},
    {"box": {"lower": [-1, -3], "upper": [1, -2]}},
    {"box": {"center": [0, 10], "size": [4, 2]}},
    {"polytope": {"normals": [[1, 1], [-1, 0], [0, -1]], "offsets": [20, -10, 1]}}
  ])");
  ASSERT_EQ(p.obstacles.size(), 4u);
  const Obstacle& sphere = p.obstacles[0];
  EXPECT_EQ(sphere.shape, ObstacleShape::Sphere);
  EXPECT_EQ(sphere.name, "pillar");
  EXPECT_EQ(sphere.center, v2(0, 3));
  EXPECT_EQ(sphere.radius, 1.5);
  EXPECT_EQ(p.obstacles[1].shape, ObstacleShape::Box);
  EXPECT_EQ(p.obstacles[1].name, "");
  EXPECT_EQ(p.obstacles[1].lower, v2(-1, -3));
  EXPECT_EQ(p.obstacles[1].upper, v2(1, -2));
  // center ± size / 2
  EXPECT_EQ(p.obstacles[2].lower, v2(-2, 9));
  EXPECT_EQ(p.obstacles[2].upper, v2(2, 11));
  const Obstacle& triangle = p.obstacles[3];  // x + y ≤ 20, x ≥ 10, y ≥ -1
  EXPECT_EQ(triangle.shape, ObstacleShape::Polytope);
  EXPECT_EQ(triangle.normals.rows(), 3);
  EXPECT_DOUBLE_EQ(obstacle_distance(triangle, v2(12, 2)), -2.0);  // inside: 2 from x = 10, 3 from y = -1
  EXPECT_DOUBLE_EQ(obstacle_distance(triangle, v2(8, 0)), 2.0);
}

TEST(ScenarioObstacles, APolygonIsThePolytopeOfItsEdges) {
  // A square listed clockwise: the same set as listed counter-clockwise, unit outward normals.
  for (const char* vertices : {"[[2, 1], [2, 3], [4, 3], [4, 1]]", "[[2, 1], [4, 1], [4, 3], [2, 3]]"}) {
    SCOPED_TRACE(vertices);
    const Obstacle o = read_obstacles(std::string(R"([{"polygon": {"vertices": )") + vertices + "}}]").obstacles[0];
    ASSERT_EQ(o.shape, ObstacleShape::Polytope);
    ASSERT_EQ(o.normals.rows(), 4);
    for (Eigen::Index k = 0; k < 4; ++k) {
      EXPECT_DOUBLE_EQ(o.normals.row(k).norm(), 1.0);
      // Outward: the centre (3, 2) is 1 inside every face.
      EXPECT_DOUBLE_EQ(o.offsets[k] - o.normals.row(k).dot(v2(3, 2)), 1.0) << "face " << k;
    }
    EXPECT_DOUBLE_EQ(obstacle_distance(o, v2(3, 2)), -1.0);
    EXPECT_DOUBLE_EQ(obstacle_distance(o, v2(7, 7)), 5.0);  // to the corner (4, 3)
    const Matrix V = obstacle_vertices(o);
    EXPECT_EQ(V.cols(), 4);
  }
  // A triangle: the projection of an outside point onto the edge's line.
  const Obstacle t = read_obstacles(R"([{"polygon": {"vertices": [[0, 10], [4, 10], [0, 14]]}}])").obstacles[0];
  EXPECT_NEAR(obstacle_distance(t, v2(4, 14)), std::sqrt(8.0), 1e-12);  // to (2, 12) on x + y = 14
}

TEST(ScenarioObstacles, TheWriterWritesThemBackExactly) {
  Problem p = read_obstacles(R"([{"sphere": {"center": [0, 3], "radius": 1.5}}])");
  p.obstacles = {Obstacle::sphere(v2(0.1, 1.0 / 3.0), std::sqrt(2.0), "pillar \u00e9"),
                 Obstacle::box(v2(-1.0 / 7.0, -3), v2(0.3, -2.2)),
                 Obstacle::polygon((Matrix(2, 3) << 0, 4.1, 0, 10, 10, 13.7).finished(), "wedge")};
  validate(p);
  const std::string text = write_scenario_json(p);
  EXPECT_NE(text.find("\"obstacles\""), std::string::npos);
  const Problem back = read_scenario_json(text);
  expect_identical(p, back);
  EXPECT_EQ(write_scenario_json(back), text);
  // Without obstacles the file has no "obstacles" key (files of before are unchanged).
  p.obstacles.clear();
  EXPECT_EQ(write_scenario_json(p).find("obstacles"), std::string::npos);
}

TEST(ScenarioObstacles, StartsInsideAnObstacleAreRefusedAtTheAgentsLine) {
  const std::string text = with_obstacles(R"([{"name": "shelf", "box": {"lower": [-6, 5.8], "upper": [-4, 7]}}])");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agents[1].x0") << e.what();
  EXPECT_EQ(e.line(), line_of(text, "\"name\": \"b\"")) << e.what();
  EXPECT_NE(std::string(e.what()).find("starts inside obstacle 0 ('shelf')"), std::string::npos) << e.what();
}

// ---- errors ---------------------------------------------------------------------------

void expect_error(const std::string& obstacles, const std::string& field, const std::string& line_text,
                  const std::string& message) {
  const std::string text = with_obstacles(obstacles);
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), field) << e.what();
  EXPECT_EQ(e.line(), line_of(text, line_text)) << e.what();
  EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
}

TEST(ScenarioObstaclesErrors, TheListAndItsEntries) {
  expect_error("{}", "obstacles", "\"obstacles\"", "expected an array of obstacles, got object");
  expect_error("[\n 3]", "obstacles[0]", "3]", "expected an object (one shape and a name), got number");
  expect_error("[\n {\"name\": \"x\"}]", "obstacles[0]", "\"name\": \"x\"", "an obstacle needs a shape: \"sphere\"");
  expect_error("[{\"sphere\": {\"center\": [0, 3], \"radius\": 1},\n \"box\": {}}]", "obstacles[0].box", "\"box\"",
               "one shape per obstacle: \"sphere\" and \"box\" both given");
  expect_error("[{\"cylinder\": {}}]", "obstacles[0].cylinder", "cylinder",
               "unknown key \"cylinder\" (allowed: sphere, box, polytope, polygon, name)");
  expect_error("[{\"sphere\": {\"centre\": [0, 3], \"radius\": 1}}]", "obstacles[0].sphere.centre", "centre",
               "unknown key \"centre\" (allowed: center, radius)");
  expect_error("[{\"sphere\": {\"radius\": 1}}]", "obstacles[0].sphere.center", "\"sphere\"",
               "missing required field \"center\"");
  expect_error("[{\"sphere\": [0, 3]}]", "obstacles[0].sphere", "\"sphere\"", "expected an object, got array");
  expect_error("[{\"name\": 7, \"sphere\": {\"center\": [0, 3], \"radius\": 1}}]", "obstacles[0].name", "\"name\": 7",
               "expected a string, got number");
}

TEST(ScenarioObstaclesErrors, SpheresAndBoxes) {
  expect_error("[{\"sphere\": {\"center\": [0, 3, 1], \"radius\": 1}}]", "obstacles[0].sphere.center", "\"center\"",
               "2 entries (the agents' position dimension, rows of C) expected, got 3");
  expect_error("[{\"sphere\": {\"center\": [0, \"inf\"], \"radius\": 1}}]", "obstacles[0].sphere.center[1]",
               "\"center\"", "must be finite");
  expect_error("[{\"sphere\": {\"center\": [0, 3], \"radius\": 0}}]", "obstacles[0].sphere.radius", "\"radius\": 0}",
               "must be finite and > 0 m, got 0");
  expect_error("[{\"box\": {\"lower\": [0, 3], \"size\": [1, 1]}}]", "obstacles[0].box.size", "\"box\"",
               "a box is \"lower\" and \"upper\", or \"center\" and \"size\": not both");
  expect_error("[{\"box\": {\"center\": [0, 3], \"size\": [1, -1]}}]", "obstacles[0].box.size[1]", "\"box\"",
               "must be > 0 m (the box's extent along that axis), got -1");
  expect_error("[{\"box\": {\"center\": [0, 3]}}]", "obstacles[0].box.size", "\"box\"", "missing required field \"size\"");
  // Checked by validate(), named in the file's terms and at the field's line.
  expect_error("[{\"box\": {\"lower\": [0, 3],\n \"upper\": [1, 2]}}]", "obstacles[0].box.upper", "\"upper\"",
               "entry 1 (2.000000) must exceed lower's (3.000000)");
}

TEST(ScenarioObstaclesErrors, Polytopes) {
  expect_error("[{\"polytope\": {\"normals\": [[1, 0, 0]], \"offsets\": [1]}}]", "obstacles[0].polytope.normals[0]",
               "\"normals\"", "2 entries (the agents' position dimension, rows of C) expected per row, got 3");
  expect_error("[{\"polytope\": {\"normals\": [], \"offsets\": []}}]", "obstacles[0].polytope.normals", "\"normals\"",
               "no faces");
  expect_error("[{\"polytope\": {\"normals\": [[1, 0], [0, 1], [-1, -1]],\n \"offsets\": [1, 1]}}]",
               "obstacles[0].polytope.offsets", "\"offsets\"", "3 entries (one b_k per row of normals) expected, got 2");
  // validate(): unbounded (a half-plane and a strip), empty.
  expect_error("[{\"polytope\": {\"normals\": [[1, 0], [-1, 0], [0, 1]],\n \"offsets\": [1, 1, 1]}}]",
               "obstacles[0].polytope.normals", "\"normals\"", "is unbounded: its faces must enclose it");
  expect_error("[{\"polytope\": {\"normals\": [[1, 0], [-1, 0], [0, 1], [0, -1]],\n \"offsets\": [1, -2, 1, 1]}}]",
               "obstacles[0].polytope.offsets", "\"offsets\"", "is empty (no vertex)");
}

TEST(ScenarioObstaclesErrors, Polygons) {
  const auto polygon = [](const std::string& vertices) {
    return "[{\"polygon\": {\"vertices\": " + vertices + "}}]";
  };
  const std::string field = "obstacles[0].polygon.vertices";
  expect_error(polygon("[[0, 10], [4, 10]]"), field, "\"vertices\"", "a polygon needs 3 to 32 vertices, got 2");
  expect_error(polygon("[[0, 10, 1], [4, 10, 1], [0, 14, 1]]"), field + "[0]", "\"vertices\"",
               "a vertex [x, y] expected, got 3 entries");
  expect_error(polygon("[[0, 10], [4, 10], [4, 10], [0, 14]]"), field, "\"vertices\"",
               "vertex 1 (4, 10) and vertex 2 coincide: leave one out");
  expect_error(polygon("[[0, 10], [2, 10], [4, 10], [0, 14]]"), field, "\"vertices\"",
               "vertices 0, 1 and 2 are collinear (a degenerate corner): leave vertex 1 (2, 10) out");
  expect_error(polygon("[[0, 10], [4, 10], [1, 11], [0, 14]]"), field, "\"vertices\"",
               "not convex: the polygon turns inward at vertex 2 (1, 11)");
  // A pentagram turns one way at every vertex, but winds round twice.
  std::string star = "[";
  for (int k = 0; k < 5; ++k) {
    const double angle = 2.0 * M_PI * (2 * k) / 5.0;
    star += (k ? ", [" : "[") + std::to_string(3 * std::cos(angle)) + ", " + std::to_string(12 + 3 * std::sin(angle)) + "]";
  }
  expect_error(polygon(star + "]"), field, "\"vertices\"", "the vertices wind round more than once");
  expect_error(polygon("[[0, 10], [4, 10], [8, 10]]"), field, "\"vertices\"", "the vertices enclose no area");
  const std::string three_d = replaced(replaced(replaced(with_obstacles(polygon("[[0, 10], [4, 10], [0, 14]]")),
                                                         "double_integrator_2d", "double_integrator_3d"),
                                                "[-5, 0], \"goal\": [5, 0]", "[-5, 0, 0], \"goal\": [5, 0, 0]"),
                                       "[-5, 6], \"goal\": [5, 6]", "[-5, 6, 0], \"goal\": [5, 6, 0]");
  const ParseError e = parse_error_of(three_d);
  EXPECT_EQ(e.field(), "obstacles[0].polygon") << e.what();
  EXPECT_NE(std::string(e.what()).find("a polygon is 2-D, the agents' positions are 3-D: give a \"polytope\""),
            std::string::npos)
      << e.what();
}

TEST(ScenarioObstaclesErrors, ObstaclesNeedVersionTwo) {
  Problem p = read_obstacles(R"([{"sphere": {"center": [0, 3], "radius": 1}}])");
  const std::string v1 = replaced(write_scenario_json(p), "\"version\": 2", "\"version\": 1");
  const ParseError e = parse_error_of(v1);
  EXPECT_EQ(e.field(), "obstacles") << e.what();
  EXPECT_NE(std::string(e.what()).find("\"obstacles\" needs \"version\": 2 (this file is version 1)"),
            std::string::npos)
      << e.what();
}

// ---- Obstacle::polygon, beyond the reader ----------------------------------------------

TEST(ObstaclePolygon, RefusesWhatIsNotAConvexPolygon) {
  test::expect_invalid([] { Obstacle::polygon(Matrix::Zero(3, 4)); }, "vertices", "each vertex has 2 entries, got 3");
  test::expect_invalid([] { Obstacle::polygon(Matrix::Zero(2, 33)); }, "vertices", "3 to 32 vertices, got 33");
  Matrix nan = (Matrix(2, 3) << 0, 1, 0, 0, 0, 1).finished();
  nan(1, 2) = std::nan("");
  test::expect_invalid([&] { Obstacle::polygon(nan); }, "vertices", "vertex 2 is not finite");
  // A hexagon: the polytope's vertices are the polygon's (obstacle_vertices, independently).
  Matrix hexagon(2, 6);
  for (int k = 0; k < 6; ++k) hexagon.col(k) = v2(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3));
  const Obstacle o = Obstacle::polygon(hexagon);
  const Matrix V = obstacle_vertices(o);
  ASSERT_EQ(V.cols(), 6);
  for (int k = 0; k < 6; ++k) {
    double nearest = INFINITY;
    for (int j = 0; j < 6; ++j) nearest = std::min(nearest, (V.col(j) - hexagon.col(k)).norm());
    EXPECT_LT(nearest, 1e-12) << "vertex " << k;
  }
}

}  // namespace
}  // namespace turboadmm
