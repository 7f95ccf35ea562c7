// Convex polygons (Obstacle::polygon): the vertex list checked and turned into the polytope of
// its edges' lines.
#include <cmath>
#include <sstream>
#include <string>

#include "turboadmm/errors.hpp"
#include "turboadmm/problem/obstacle.hpp"

namespace turboadmm {

namespace {

[[noreturn]] void reject(const std::string& message) { throw InvalidInputError("vertices", message); }

std::string vertex_words(int k, const Matrix& V) {
  std::ostringstream s;
  s << "vertex " << k << " (" << V(0, k) << ", " << V(1, k) << ")";
  return s.str();
}

void require_polygon_shape(const Matrix& V) {
  if (V.cols() < 3 || V.cols() > kMaxPolytopeFaces)
    reject("a polygon needs 3 to " + std::to_string(kMaxPolytopeFaces) + " vertices, got " +
           std::to_string(V.cols()));
  if (V.rows() != 2)
    reject("a polygon is 2-D: each vertex has 2 entries, got " + std::to_string(V.rows()));
  for (Eigen::Index k = 0; k < V.cols(); ++k)
    if (!V.col(k).allFinite()) reject("vertex " + std::to_string(k) + " is not finite");
}

// z of (b − a) × (c − b): > 0 for a left (counter-clockwise) turn at b.
double turn(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - b;
  return u.x() * v.y() - u.y() * v.x();
}

// Twice the signed area (shoelace): > 0 for vertices listed counter-clockwise.
double twice_signed_area(const Matrix& V) {
  double sum = 0.0;
  for (Eigen::Index k = 0; k < V.cols(); ++k) {
    const Eigen::Index next = (k + 1) % V.cols();
    sum += V(0, k) * V(1, next) - V(0, next) * V(1, k);
  }
  return sum;
}

// +1 counter-clockwise, −1 clockwise (the area's sign); every turn strict and of that sign.
double checked_orientation(const Matrix& V, double scale) {
  const int count = static_cast<int>(V.cols());
  const double tiny = 1e-12 * scale * scale;
  for (int k = 0; k < count; ++k) {
    const int next = (k + 1) % count;
    if ((V.col(next) - V.col(k)).norm() <= 1e-12 * scale)
      reject(vertex_words(k, V) + " and vertex " + std::to_string(next) + " coincide: leave one out");
  }
  const double area = twice_signed_area(V);
  if (std::abs(area) <= tiny) reject("the vertices enclose no area");
  const double sign = area > 0.0 ? 1.0 : -1.0;
  for (int k = 0; k < count; ++k) {
    const int prev = (k + count - 1) % count, next = (k + 1) % count;
    const double z = turn(V.col(prev), V.col(k), V.col(next));
    const double lengths = (V.col(k) - V.col(prev)).norm() * (V.col(next) - V.col(k)).norm();
    if (std::abs(z) <= 1e-9 * lengths)  // an angle below 1e-9 rad
      reject("vertices " + std::to_string(prev) + ", " + std::to_string(k) + " and " + std::to_string(next) +
             " are collinear (a degenerate corner): leave " + vertex_words(k, V) + " out");
    if (z * sign < 0.0)
      reject("not convex: the polygon turns inward at " + vertex_words(k, V) +
             " (list the vertices of a convex polygon in order around it)");
  }
  return sign;
}

}  // namespace

Obstacle Obstacle::polygon(const Matrix& V, std::string name) {
  require_polygon_shape(V);
  const int count = static_cast<int>(V.cols());
  const double scale = std::max(1.0, V.lpNorm<Eigen::Infinity>());
  const double sign = checked_orientation(V, scale);
  Matrix normals(count, 2);
  Vector offsets(count);
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector2d edge = V.col((k + 1) % count) - V.col(k);
    const Eigen::Vector2d outward = sign * Eigen::Vector2d(edge.y(), -edge.x()) / edge.norm();
    normals.row(k) = outward.transpose();
    offsets[k] = outward.dot(V.col(k));
  }
  // Turns of one sign can still wind round more than once (a pentagram): then some vertex lies
  // beyond another edge's line.
  for (int k = 0; k < count; ++k)
    for (int j = 0; j < count; ++j)
      if (normals.row(k).dot(V.col(j)) - offsets[k] > 1e-12 * scale)
        reject("not convex: " + vertex_words(j, V) + " lies outside the line of the edge from vertex " +
               std::to_string(k) + " to vertex " + std::to_string((k + 1) % count) +
               " (the vertices wind round more than once)");
  return polytope(std::move(normals), std::move(offsets), std::move(name));
}

}  // namespace turboadmm
