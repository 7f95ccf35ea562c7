#pragma once
// Type-II Anderson acceleration of a fixed-point map z ↦ T(z) (Walker & Ni 2011; Zhang,
// O'Donoghue & Boyd 2020), memory m. Given the last step (z, T z), propose
//   z⁺ = T z − ΔF γ,   γ = argmin ‖g − ΔG γ‖ (+ a relative Tikhonov term),
// where g = T z − z, and the columns of ΔG / ΔF are the differences of successive g / T z.
// Storage is sized once (m columns of the largest state); propose() does not allocate. The
// state in use may be shorter (the active pair copies): reset(size) sets it.

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

class AndersonAccelerator {
 public:
  AndersonAccelerator(Eigen::Index size, int memory, double regularization = 1e-10);

  // Forget the history (after the map changed: new normals, new elastic weight).
  void reset();
  // … and use the first `size` entries of the storage (≤ the constructor's size).
  void reset(Eigen::Index size);
  Eigen::Index size() const { return size_; }
  // z: the point the step started from; tz: the step's result T(z). Writes the proposal into
  // `out` (T z itself while there is no history). `out` may alias `tz`.
  void propose(const Eigen::Ref<const Vector>& z, const Eigen::Ref<const Vector>& tz, Eigen::Ref<Vector> out);
  int columns() const { return columns_; }

 private:
  int memory_;
  double regularization_;
  Eigen::Index size_;
  Matrix dG_, dF_;        // size × memory, ring buffer
  Matrix gram_;           // ΔGᵀΔG, memory × memory
  Vector g_prev_, tz_prev_, g_;
  Vector rhs_, gamma_;
  Matrix system_;
  bool has_previous_ = false;
  int columns_ = 0, next_ = 0;
};

}  // namespace turboadmm::detail
