#pragma once
// Static obstacles (Problem::obstacles) (docs/design.md §2.5): every agent keeps its position C x_t at least its
// radius r_i away from every obstacle at t = 1..T (t = 0 is checked at validation):
//
//   dist(C_i x_i,t, O) ≥ r_i,   dist(p, O) = min over x in O of ‖p − x‖.
//
// Shapes: a sphere (a circle in 2-D), an axis-aligned box, a convex polytope {p : A p ≤ b}.
// The constraint is nonconvex (the outside of a convex set); it is linearized like the pairs
// (convexification/linearization.hpp) into one half-space per row, inside the agent's own QP.

#include <string>
#include <vector>

#include <Eigen/Core>

namespace turboadmm {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

enum class ObstacleShape { Sphere, Box, Polytope };
const char* to_string(ObstacleShape shape);  // "sphere" / "box" / "polytope"

// At most this many faces per polytope (its projection enumerates sets of up to d_p faces).
constexpr int kMaxPolytopeFaces = 32;

struct Obstacle {
  std::string name;
  ObstacleShape shape = ObstacleShape::Sphere;
  Vector center;   // Sphere: d_p entries
  double radius = 0.0;  // Sphere: > 0
  Vector lower, upper;  // Box: d_p entries each, lower < upper
  Matrix normals;  // Polytope: one row a_k per face (faces × d_p, any positive scale)
  Vector offsets;  // Polytope: b_k; the obstacle is {p : a_kᵀ p ≤ b_k for every face k}

  static Obstacle sphere(Vector center, double radius, std::string name = {});
  static Obstacle box(Vector lower, Vector upper, std::string name = {});
  static Obstacle polytope(Matrix normals, Vector offsets, std::string name = {});
  // A convex polygon in 2-D from its vertices (2 × count, in order around it, either way
  // round) as the polytope of its edges' lines (unit outward normals). Throws
  // InvalidInputError("vertices", …) on fewer than 3 or more than kMaxPolytopeFaces vertices,
  // non-finite ones, coinciding or collinear neighbours, and lists that are not convex.
  static Obstacle polygon(const Matrix& vertices, std::string name = {});
  int dim() const;  // its position dimension
};

// Where a point is relative to an obstacle, and the half-space that linearizes the constraint
// there: every p with normalᵀ p ≥ offset + r is at least r from the obstacle (conservative:
// offset ≥ max over the obstacle of normalᵀ x), with equality of the distance at `point`
// itself when the point is outside (the half-space is tangent to the inflated obstacle).
struct ObstacleProximity {
  // Signed: the distance to the obstacle outside, minus the distance to its boundary inside.
  double distance = 0.0;
  // Unit; outside: (p − q)/‖p − q‖, q the closest point; inside (or on the boundary): away from
  // the obstacle's centre (a box's middle, a polytope's vertex mean).
  Vector normal;
  double offset = 0.0;  // the obstacle's extent along normal (see above)
};

// Expects a valid obstacle (validate()). At the centre itself the normal is the first axis. A
// polytope's interior points enumerate its vertices (O(faces^d)).
ObstacleProximity obstacle_proximity(const Obstacle& obstacle, const Eigen::Ref<const Vector>& point);
double obstacle_distance(const Obstacle& obstacle, const Eigen::Ref<const Vector>& point);  // signed

// max over the obstacle of nᵀx (a polytope's over its vertices).
double obstacle_support(const Obstacle& obstacle, const Eigen::Ref<const Vector>& n);
// A sphere's centre, a box's middle, a polytope's vertex mean.
Vector obstacle_centre(const Obstacle& obstacle);

// An axis-aligned box around the obstacle (d_p × 2: lower, upper; a polytope's from its vertices).
Matrix obstacle_bounds(const Obstacle& obstacle);
// A box's 2^d corners and a polytope's vertices (d_p × count, no duplicates); none for a sphere.
Matrix obstacle_vertices(const Obstacle& obstacle);
// The vertices of {x : A x ≤ b} in 1-3 dimensions (intersections of d faces' planes that
// satisfy every face), none when it is empty or has no vertex.
Matrix polytope_vertices(const Matrix& A, const Vector& b);
// Whether a polyhedron {x : A x ≤ b} that has a vertex is bounded (no ray v ≠ 0 with A v ≤ 0).
bool polytope_is_bounded(const Matrix& A);

}  // namespace turboadmm
