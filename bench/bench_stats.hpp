#pragma once
// Summary statistics shared by the benchmark programs.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "turboadmm/turboadmm.hpp"

namespace turboadmm::bench {

// A run counts as solved only if its trajectory passes the problem's checks, recomputed here
// (separation, dynamics, boxes), not taken from the solver's word.
inline bool passes_checks(const Problem& p, const SqpResult& r) {
  return is_solved(r.status) && min_separation(p, r.trajectory).clearance() >= -1e-6 &&
         dynamics_residual(p, r.trajectory) <= 1e-6 && bound_violation(p, r.trajectory) <= 1e-6;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

inline double mean(const std::vector<double>& v) {
  return v.empty() ? NAN : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

inline double stddev(const std::vector<double>& v) {  // sample standard deviation
  if (v.size() < 2) return NAN;
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace turboadmm::bench
