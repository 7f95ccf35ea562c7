#include "backends/admm/updatable_cholesky.hpp"

#include <cmath>

namespace turboadmm::detail {

void UpdatableCholesky::reserve(int capacity) {
  capacity_ = capacity;
  size_ = 0;
  data_.assign(static_cast<size_t>(capacity) * capacity, 0.0);
  scratch_.assign(static_cast<size_t>(capacity), 0.0);
}

bool UpdatableCholesky::append(const double* s, double relative_pivot) {
  if (size_ >= capacity_) return false;
  const int n = size_;
  double* row = &at(n, 0);
  double d = s[n];
  for (int j = 0; j < n; ++j) {  // row = L⁻¹ s, by forward substitution along L's rows
    const double* Lj = &at(j, 0);
    double v = s[j];
    for (int k = 0; k < j; ++k) v -= Lj[k] * row[k];
    v /= Lj[j];
    row[j] = v;
    d -= v * v;
  }
  if (!(s[n] > 0.0) || !(d > relative_pivot * s[n])) return false;
  row[n] = std::sqrt(d);
  ++size_;
  return true;
}

void UpdatableCholesky::remove(int k) {
  const int n = size_;
  // The trailing block's S = L22 L22ᵀ + v vᵀ (v: column k below the diagonal) loses no rows but
  // column k: refactor it by a rank-one update, then close the gap.
  double* v = scratch_.data();
  for (int i = k + 1; i < n; ++i) v[i] = at(i, k);
  for (int j = k + 1; j < n; ++j) {
    const double Ljj = at(j, j), r = std::hypot(Ljj, v[j]);
    const double c = r / Ljj, s = v[j] / Ljj;
    at(j, j) = r;
    for (int i = j + 1; i < n; ++i) {
      const double Lij = (at(i, j) + s * v[i]) / c;
      v[i] = c * v[i] - s * Lij;
      at(i, j) = Lij;
    }
  }
  for (int i = k; i + 1 < n; ++i) {  // rows k+1.. move up, their columns k+1.. move left
    double* dst = &at(i, 0);
    const double* src = &at(i + 1, 0);
    for (int j = 0; j < k; ++j) dst[j] = src[j];
    for (int j = k; j <= i; ++j) dst[j] = src[j + 1];
  }
  --size_;
}

void UpdatableCholesky::solve_in_place(double* x) const {
  const int n = size_;
  for (int i = 0; i < n; ++i) {  // L y = x
    const double* Li = &at(i, 0);
    double v = x[i];
    for (int k = 0; k < i; ++k) v -= Li[k] * x[k];
    x[i] = v / Li[i];
  }
  for (int i = n - 1; i >= 0; --i) {  // Lᵀ x = y, along L's rows
    const double* Li = &at(i, 0);
    x[i] /= Li[i];
    const double xi = x[i];
    for (int k = 0; k < i; ++k) x[k] -= Li[k] * xi;
  }
}

void UpdatableCholesky::copy_lower(Matrix& L) const {
  L.setZero(size_, size_);
  for (int i = 0; i < size_; ++i)
    for (int j = 0; j <= i; ++j) L(i, j) = at(i, j);
}

void UpdatableCholesky::assign_lower(const Matrix& L) {
  size_ = static_cast<int>(L.rows());
  for (int i = 0; i < size_; ++i)
    for (int j = 0; j <= i; ++j) at(i, j) = L(i, j);
}

}  // namespace turboadmm::detail
