#pragma once
// The Cholesky factor L Lᵀ = S of a symmetric positive definite matrix whose rows and columns
// come and go one at a time (internal): an active-set step adds or drops a few constraints of
// the working set, and refactoring S = Aw H⁻¹ Awᵀ each time costs O(nw³) where one change
// costs O(nw²) (Golub & Van Loan §6.5.4). L is kept row-major in a fixed capacity, so that no
// change allocates.

#include <vector>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

class UpdatableCholesky {
 public:
  void reserve(int capacity);  // allocates; drops the factor
  int capacity() const { return capacity_; }
  int size() const { return size_; }
  void clear() { size_ = 0; }

  // Appends a row and column: s[0..size) its entries against the present rows, s[size] its
  // diagonal. False (nothing changes) when the pivot left, s[size] − |L⁻¹s|², is at most
  // relative_pivot × s[size] (the new row depends on the others), or the capacity is full.
  bool append(const double* s, double relative_pivot);
  // Removes row and column k: the rows below are restored by a rank-one update of their
  // trailing factor (Givens rotations), O((size − k)²).
  void remove(int k);
  // x ← S⁻¹ x (size() entries).
  void solve_in_place(double* x) const;
  // The factor as a dense lower-triangular matrix (size() × size()).
  void copy_lower(Matrix& L) const;
  // The factor of a dense lower-triangular L (its strict upper part is not read).
  void assign_lower(const Matrix& L);

 private:
  double& at(int i, int j) { return data_[static_cast<size_t>(i) * capacity_ + j]; }
  const double& at(int i, int j) const { return data_[static_cast<size_t>(i) * capacity_ + j]; }

  int capacity_ = 0, size_ = 0;
  std::vector<double> data_;     // capacity² entries, row i at i·capacity
  mutable std::vector<double> scratch_;
};

}  // namespace turboadmm::detail
