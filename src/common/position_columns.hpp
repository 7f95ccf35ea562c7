#pragma once
// Column t of d_p-row column-major position arrays (internal), by plain loops: the period ends
// (copy changes, re-linearization, the stationarity test) and the separation checks visit every
// pair and step, and Eigen's dynamic-size column expressions cost several times the few flops
// of a 2-D or 3-D column.

#include <algorithm>
#include <cmath>

namespace turboadmm::detail {

inline double column_distance_squared(const double* p, const double* q, int dp, int t) {
  double sum = 0.0;
  for (int k = 0; k < dp; ++k) {
    const double g = p[dp * t + k] - q[dp * t + k];
    sum += g * g;
  }
  return sum;
}

inline double column_distance(const double* p, const double* q, int dp, int t) {
  return std::sqrt(column_distance_squared(p, q, dp, t));
}

// out[t] = ‖p_t − q_t‖² for t = 0..steps − 1 (the same sums as column_distance's), the 2-D case
// at compile time: the loops over every pair and step test distances against thresholds, and
// comparing squares skips a square root per pair and step (sqrt is monotone: sqrt(min) = min(sqrt)).
inline void squared_distances(const double* p, const double* q, int dp, int steps, double* out) {
  if (dp == 2) {
    for (int t = 0; t < steps; ++t) out[t] = column_distance_squared(p, q, 2, t);
  } else {
    for (int t = 0; t < steps; ++t) out[t] = column_distance_squared(p, q, dp, t);
  }
}

inline double column_norm(const double* p, int dp, int t) {
  double sum = 0.0;
  for (int k = 0; k < dp; ++k) sum += p[dp * t + k] * p[dp * t + k];
  return std::sqrt(sum);
}

inline double column_max_abs(const double* p, int dp, int t) {
  double m = 0.0;
  for (int k = 0; k < dp; ++k) m = std::max(m, std::abs(p[dp * t + k]));
  return m;
}

}  // namespace turboadmm::detail
