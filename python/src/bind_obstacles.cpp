// Static obstacles (problem/obstacle.hpp): the shapes, their geometry, and the least clearance
// of a trajectory.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/problem/obstacle.hpp"
#include "turboadmm/problem/trajectory.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace turboadmm::python {
namespace {

std::string number_repr(double x) { return py::repr(py::float_(x)).cast<std::string>(); }

std::string obstacle_repr(const Obstacle& o) {
  std::string out = std::string("Obstacle.") + to_string(o.shape) + "(";
  switch (o.shape) {
    case ObstacleShape::Sphere: out += "radius=" + number_repr(o.radius); break;
    case ObstacleShape::Box: out += "dim=" + std::to_string(o.dim()); break;
    case ObstacleShape::Polytope: out += std::to_string(o.normals.rows()) + " faces"; break;
  }
  return out + (o.name.empty() ? "" : ", name='" + o.name + "'") + ")";
}

// Vertices are columns (2 × count, as obstacle_vertices returns them): a list of [x, y] rows
// is told to transpose (rather than read as vertices of `count` entries).
Obstacle polygon(const Matrix& vertices, std::string name) {
  if (vertices.rows() != 2 && vertices.cols() == 2)
    throw InvalidInputError("vertices", "the vertices are the columns (2 × count, like obstacle_vertices), got " +
                                            std::to_string(vertices.rows()) + " × 2: transpose a list of [x, y] rows");
  return Obstacle::polygon(vertices, std::move(name));
}

void bind_obstacle_class(py::module_& m) {
  py::enum_<ObstacleShape>(m, "ObstacleShape", "Sphere, Box or Polytope; str() gives the scenario file's name.")
      .value("Sphere", ObstacleShape::Sphere)
      .value("Box", ObstacleShape::Box)
      .value("Polytope", ObstacleShape::Polytope)
      .def("__str__", [](ObstacleShape s) { return std::string(to_string(s)); });
  py::class_<Obstacle>(m, "Obstacle",
                       "A static obstacle every agent keeps out of by its radius: dist(C x_t, O) >= r_i. Made by "
                       "Obstacle.sphere, .box, .polytope or .polygon; the fields of other shapes are empty.")
      .def_static("sphere", &Obstacle::sphere, "center"_a, "radius"_a, "name"_a = "",
                  "The ball |p - center| <= radius (a circle in 2-D).")
      .def_static("box", &Obstacle::box, "lower"_a, "upper"_a, "name"_a = "", "The box lower <= p <= upper.")
      .def_static("polytope", &Obstacle::polytope, "normals"_a, "offsets"_a, "name"_a = "",
                  "{p : normals @ p <= offsets}: one row a_k per face, bounded and non-empty (validate checks).")
      .def_static("polygon", &polygon, "vertices"_a, "name"_a = "",
                  "A convex 2-D polygon from its vertices, the columns of a 2 × count array in order around it, "
                  "as the polytope of its edges; raises InvalidInputError (field 'vertices') otherwise.")
      .def_readwrite("name", &Obstacle::name)
      .def_readonly("shape", &Obstacle::shape)
      .def_readonly("center", &Obstacle::center, "Sphere: d entries.")
      .def_readonly("radius", &Obstacle::radius, "Sphere: m.")
      .def_readonly("lower", &Obstacle::lower, "Box: d entries.")
      .def_readonly("upper", &Obstacle::upper, "Box: d entries.")
      .def_readonly("normals", &Obstacle::normals, "Polytope: faces × d.")
      .def_readonly("offsets", &Obstacle::offsets, "Polytope: one per face.")
      .def_property_readonly("dim", &Obstacle::dim, "Its position dimension.")
      .def("distance", [](const Obstacle& o, const Vector& p) { return obstacle_distance(o, p); }, "point"_a,
           "Signed distance: outside the distance to it, inside minus the distance to its boundary.")
      .def("vertices", &obstacle_vertices, "A box's corners and a polytope's vertices, d × count; none for a sphere.")
      .def("bounds", &obstacle_bounds, "An axis-aligned box around it, d × 2 (lower, upper).")
      .def("__repr__", &obstacle_repr);
}

}  // namespace

void bind_obstacle_measures(py::module_& m) {
  py::class_<ObstacleClearance>(m, "ObstacleClearance",
                                "The agent, obstacle and step with the least clearance = distance - required "
                                "(the agent's radius); clearance inf and indices -1 without obstacles.")
      .def_readonly("clearance", &ObstacleClearance::clearance)
      .def_readonly("distance", &ObstacleClearance::distance, "Signed, as Obstacle.distance.")
      .def_readonly("required", &ObstacleClearance::required)
      .def_readonly("agent", &ObstacleClearance::agent)
      .def_readonly("obstacle", &ObstacleClearance::obstacle)
      .def_readonly("step", &ObstacleClearance::step)
      .def("__repr__", [](const ObstacleClearance& c) {
        return "ObstacleClearance(clearance=" + number_repr(c.clearance) + ", agent=" + std::to_string(c.agent) +
               ", obstacle=" + std::to_string(c.obstacle) + ", step=" + std::to_string(c.step) + ")";
      });
  m.def("min_obstacle_clearance", &min_obstacle_clearance, "problem"_a, "trajectory"_a,
        "The agent, obstacle and step t = 0..T with the least clearance.");
  m.def("obstacle_distance", [](const Obstacle& o, const Vector& p) { return obstacle_distance(o, p); },
        "obstacle"_a, "point"_a, "Signed distance (negative inside).");
  m.def("obstacle_vertices", &obstacle_vertices, "obstacle"_a,
        "A box's corners and a polytope's vertices, d × count (columns); none for a sphere.");
}

void bind_obstacles(py::module_& m) { bind_obstacle_class(m); }

}  // namespace turboadmm::python
