// Obstacle geometry: signed distances, closest points and the linearizing half-spaces.
#include "turboadmm/problem/obstacle.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace turboadmm {

const char* to_string(ObstacleShape shape) {
  switch (shape) {
    case ObstacleShape::Sphere: return "sphere";
    case ObstacleShape::Box: return "box";
    case ObstacleShape::Polytope: return "polytope";
  }
  return "unknown";
}

Obstacle Obstacle::sphere(Vector center, double radius, std::string name) {
  Obstacle o;
  o.name = std::move(name);
  o.shape = ObstacleShape::Sphere;
  o.center = std::move(center);
  o.radius = radius;
  return o;
}

Obstacle Obstacle::box(Vector lower, Vector upper, std::string name) {
  Obstacle o;
  o.name = std::move(name);
  o.shape = ObstacleShape::Box;
  o.lower = std::move(lower);
  o.upper = std::move(upper);
  return o;
}

Obstacle Obstacle::polytope(Matrix normals, Vector offsets, std::string name) {
  Obstacle o;
  o.name = std::move(name);
  o.shape = ObstacleShape::Polytope;
  o.normals = std::move(normals);
  o.offsets = std::move(offsets);
  return o;
}

int Obstacle::dim() const {
  switch (shape) {
    case ObstacleShape::Sphere: return static_cast<int>(center.size());
    case ObstacleShape::Box: return static_cast<int>(lower.size());
    case ObstacleShape::Polytope: return static_cast<int>(normals.cols());
  }
  return 0;
}

namespace {

Vector first_axis(Eigen::Index d) {
  Vector e = Vector::Zero(d);
  if (d > 0) e[0] = 1.0;
  return e;
}

ObstacleProximity sphere_proximity(const Obstacle& o, const Eigen::Ref<const Vector>& p) {
  ObstacleProximity out;
  const Vector gap = p - o.center;
  const double r = gap.norm();
  out.normal = r > 0.0 ? Vector(gap / r) : first_axis(p.size());
  out.distance = r - o.radius;
  out.offset = out.normal.dot(o.center) + o.radius;
  return out;
}

// A point inside (or on) an obstacle has no closest point outside it: its normal points away
// from the obstacle's centre, which turns smoothly as a reference crosses the obstacle (the
// nearest face's would jump between faces from one step to the next, asking the agent to leap
// across the obstacle in one step), with the obstacle's support along it as the offset.
Vector radial_normal(const Eigen::Ref<const Vector>& p, const Vector& centre) {
  const Vector gap = p - centre;
  const double r = gap.norm();
  return r > 0.0 ? Vector(gap / r) : first_axis(p.size());
}

ObstacleProximity box_proximity(const Obstacle& o, const Eigen::Ref<const Vector>& p) {
  ObstacleProximity out;
  const Vector q = p.cwiseMax(o.lower).cwiseMin(o.upper);
  const Vector gap = p - q;
  const double r = gap.norm();
  if (r > 0.0) {
    out.normal = gap / r;
    out.distance = r;
    out.offset = out.normal.dot(q);
    return out;
  }
  double depth = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < p.size(); ++k) depth = std::min({depth, p[k] - o.lower[k], o.upper[k] - p[k]});
  const Vector centre = 0.5 * (o.lower + o.upper), half = 0.5 * (o.upper - o.lower);
  out.normal = radial_normal(p, centre);
  out.distance = -depth;
  out.offset = out.normal.dot(centre) + out.normal.cwiseAbs().dot(half);  // the box's support
  return out;
}

// f(set, size) for every increasing tuple of `size` face indices out of `faces`, until f
// returns true (then true).
template <class F>
bool any_face_set(int faces, int size, F&& f) {
  int set[3] = {0, 1, 2};
  if (size > faces) return false;
  while (true) {
    if (f(set)) return true;
    int k = size - 1;
    while (k >= 0 && set[k] == faces - size + k) --k;
    if (k < 0) return false;
    ++set[k];
    for (int l = k + 1; l < size; ++l) set[l] = set[l - 1] + 1;
  }
}

double feasibility_tolerance(const Matrix& A, const Vector& b, double point_scale) {
  return 1e-10 * std::max(1.0, point_scale + b.lpNorm<Eigen::Infinity>()) *
         std::max(1.0, A.rowwise().norm().maxCoeff());
}

// The closest point of {x : A x ≤ b} to p outside it: the projection onto the faces of some
// set S of at most d faces (x = p − A_Sᵀλ, A_S A_Sᵀ λ = A_S p − b_S) with λ ≥ 0 and A x ≤ b.
// The projection is unique, so the first such set is it; sets are tried by size (most
// closest points lie on one face). False only if rounding rejected every set.
bool project_outside(const Matrix& A, const Vector& b, const Eigen::Ref<const Vector>& p, Vector& q) {
  const int faces = static_cast<int>(A.rows()), d = static_cast<int>(A.cols());
  const double tol = feasibility_tolerance(A, b, p.lpNorm<Eigen::Infinity>());
  Matrix AS, G;
  Vector lam, rhs;
  for (int size = 1; size <= std::min(d, 3); ++size) {
    const bool found = any_face_set(faces, size, [&](const int* set) {
      AS.resize(size, d);
      rhs.resize(size);
      for (int k = 0; k < size; ++k) {
        AS.row(k) = A.row(set[k]);
        rhs[k] = A.row(set[k]).dot(p) - b[set[k]];
      }
      G.noalias() = AS * AS.transpose();
      const Eigen::LDLT<Matrix> ldlt(G);
      if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12 * G.diagonal().maxCoeff()))
        return false;  // dependent faces
      lam = ldlt.solve(rhs);
      if (lam.minCoeff() < -tol) return false;
      q = p - AS.transpose() * lam;
      return ((A * q - b).array() <= tol).all();
    });
    if (found) return true;
  }
  return false;
}

ObstacleProximity polytope_proximity(const Obstacle& o, const Eigen::Ref<const Vector>& p) {
  ObstacleProximity out;
  const Vector norms = o.normals.rowwise().norm();
  const Vector residual = ((o.normals * p - o.offsets).array() / norms.array()).matrix();  // signed, per face
  Eigen::Index face = 0;
  const double worst = residual.maxCoeff(&face);
  Vector q;
  if (worst > 0.0 && project_outside(o.normals, o.offsets, p, q)) {
    const Vector gap = p - q;
    const double r = gap.norm();
    if (r > 0.0) {
      out.normal = gap / r;
      out.distance = r;
      // q maximizes normalᵀx over the polytope (normal lies in its normal cone at q).
      out.offset = out.normal.dot(q);
      return out;
    }
  }
  out.distance = worst;
  const Matrix V = polytope_vertices(o.normals, o.offsets);
  if (worst > 0.0 || V.cols() == 0) {
    // A rounding-rejected projection: the face farthest outside bounds the polytope (offset
    // b_k/‖a_k‖ ≥ the extent along its normal).
    out.normal = o.normals.row(face).transpose() / norms[face];
    out.offset = o.offsets[face] / norms[face];
    return out;
  }
  // Inside or on the boundary: radial from the vertices' mean, the support over the vertices.
  out.normal = radial_normal(p, V.rowwise().mean());
  out.offset = (out.normal.transpose() * V).maxCoeff();
  return out;
}

}  // namespace

Matrix polytope_vertices(const Matrix& A, const Vector& b) {
  const int faces = static_cast<int>(A.rows()), d = static_cast<int>(A.cols());
  std::vector<Vector> found;
  if (d < 1 || d > 3) return Matrix(d, 0);
  const double tol = feasibility_tolerance(A, b, 0.0);
  Matrix AS(d, d);
  Vector rhs(d);
  any_face_set(faces, d, [&](const int* set) {
    for (int k = 0; k < d; ++k) {
      AS.row(k) = A.row(set[k]);
      rhs[k] = b[set[k]];
    }
    const Eigen::FullPivLU<Matrix> lu(AS);
    if (lu.rank() < d) return false;
    const Vector v = lu.solve(rhs);
    if (!((A * v - b).array() <= tol * std::max(1.0, v.lpNorm<Eigen::Infinity>())).all()) return false;
    for (const Vector& w : found)
      if ((w - v).lpNorm<Eigen::Infinity>() <= tol * std::max(1.0, v.lpNorm<Eigen::Infinity>())) return false;
    found.push_back(v);
    return false;  // all of them
  });
  Matrix V(d, static_cast<Eigen::Index>(found.size()));
  for (std::size_t k = 0; k < found.size(); ++k) V.col(static_cast<Eigen::Index>(k)) = found[k];
  return V;
}

bool polytope_is_bounded(const Matrix& A) {
  const int faces = static_cast<int>(A.rows()), d = static_cast<int>(A.cols());
  // An unbounded polyhedron with a vertex has an extreme ray v ≠ 0 with A v ≤ 0, on d − 1
  // independent faces' planes: in 1-D ±1, in 2-D perpendicular to a face, in 3-D the cross
  // product of two faces' normals.
  const double tol = 1e-12 * std::max(1.0, A.rowwise().norm().maxCoeff());
  auto recedes = [&](const Vector& v) {
    if (!(v.norm() > 0.0)) return false;
    const Vector u = v / v.norm();
    return ((A * u).array() <= tol).all() || ((A * (-u)).array() <= tol).all();
  };
  if (d == 1) return !recedes(Vector::Ones(1));
  if (d == 2)
    return !any_face_set(faces, 1, [&](const int* set) {
      return recedes(Eigen::Vector2d(-A(set[0], 1), A(set[0], 0)));
    });
  if (d == 3)
    return !any_face_set(faces, 2, [&](const int* set) {
      const Eigen::Vector3d a = A.row(set[0]).transpose(), c = A.row(set[1]).transpose();
      return recedes(a.cross(c));
    });
  return false;
}

Matrix obstacle_vertices(const Obstacle& o) {
  const int d = o.dim();
  switch (o.shape) {
    case ObstacleShape::Sphere: return Matrix(d, 0);
    case ObstacleShape::Box: {
      Matrix V(d, 1 << d);
      for (int c = 0; c < (1 << d); ++c)
        for (int k = 0; k < d; ++k) V(k, c) = (c >> k) & 1 ? o.upper[k] : o.lower[k];
      return V;
    }
    case ObstacleShape::Polytope: return polytope_vertices(o.normals, o.offsets);
  }
  return Matrix(d, 0);
}

double obstacle_support(const Obstacle& o, const Eigen::Ref<const Vector>& n) {
  switch (o.shape) {
    case ObstacleShape::Sphere: return n.dot(o.center) + o.radius * n.norm();
    case ObstacleShape::Box: return n.dot(0.5 * (o.lower + o.upper)) + n.cwiseAbs().dot(0.5 * (o.upper - o.lower));
    case ObstacleShape::Polytope: return (n.transpose() * polytope_vertices(o.normals, o.offsets)).maxCoeff();
  }
  return 0.0;
}

Vector obstacle_centre(const Obstacle& o) {
  switch (o.shape) {
    case ObstacleShape::Sphere: return o.center;
    case ObstacleShape::Box: return 0.5 * (o.lower + o.upper);
    case ObstacleShape::Polytope: return polytope_vertices(o.normals, o.offsets).rowwise().mean();
  }
  return Vector();
}

Matrix obstacle_bounds(const Obstacle& o) {
  const int d = o.dim();
  Matrix bounds(d, 2);
  if (o.shape == ObstacleShape::Sphere) {
    bounds.col(0) = o.center.array() - o.radius;
    bounds.col(1) = o.center.array() + o.radius;
  } else if (o.shape == ObstacleShape::Box) {
    bounds.col(0) = o.lower;
    bounds.col(1) = o.upper;
  } else {
    const Matrix V = obstacle_vertices(o);
    bounds.col(0) = V.rowwise().minCoeff();
    bounds.col(1) = V.rowwise().maxCoeff();
  }
  return bounds;
}

ObstacleProximity obstacle_proximity(const Obstacle& o, const Eigen::Ref<const Vector>& p) {
  switch (o.shape) {
    case ObstacleShape::Sphere: return sphere_proximity(o, p);
    case ObstacleShape::Box: return box_proximity(o, p);
    case ObstacleShape::Polytope: return polytope_proximity(o, p);
  }
  return {};
}

double obstacle_distance(const Obstacle& o, const Eigen::Ref<const Vector>& p) {
  if (o.shape == ObstacleShape::Sphere) return (p - o.center).norm() - o.radius;
  return obstacle_proximity(o, p).distance;
}

}  // namespace turboadmm
