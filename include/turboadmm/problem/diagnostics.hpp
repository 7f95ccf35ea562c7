#pragma once
// Warnings about valid but ill-conditioned problems. validate() rejects what cannot be
// solved; diagnose() flags what can be solved only inaccurately, or means something the
// user probably did not intend (a rank-deficient C measures distances in fewer dimensions).

#include <string>
#include <vector>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm {

struct Diagnostic {
  std::string field;    // e.g. "agents[1].A"
  std::string message;  // what is wrong and why it matters
  std::string to_string() const { return field.empty() ? message : field + ": " + message; }
};

struct DiagnosticThresholds {
  // Ratio of the largest to the smallest nonzero |entry| of A, B, Q, R, Q_T: beyond 1e12
  // double precision keeps fewer than 4 digits of the small entries in a sum with the large.
  double max_dynamic_range = 1e12;
  // Condition number of R (σ_max/σ_min): the QP backends factor it, or matrices built on it.
  double max_condition_number = 1e10;
  // C counts as rank-deficient when a singular value is below this times the largest.
  double rank_tolerance = 1e-9;
};

// One Diagnostic per finding, in agent order; empty for a well-conditioned problem.
// Expects a problem that passed validate().
std::vector<Diagnostic> diagnose(const Problem& problem, const DiagnosticThresholds& thresholds = {});

}  // namespace turboadmm
