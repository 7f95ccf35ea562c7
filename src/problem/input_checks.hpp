#pragma once
// The entry checks that validate() and apply_parameters() share (internal): one message each,
// whichever field path names the offender.

#include <string>
#include <vector>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

// Throws InvalidInputError(field, "entry (r, c) is nan; all entries must be finite").
void require_finite(const Matrix& m, const std::string& field);

// InvalidInputError(field, "infeasible start: agents i and j start d m apart, closer than …").
[[noreturn]] void throw_infeasible_start(const AgentPair& pair, double distance, double d_safe, const std::string& field);

// Throws that for the first pair of `p` whose starts x0[i], x0[j] (one per agent) are closer
// than d_safe − tolerance, naming x0_field(j).
template <class FieldOf>
void require_start_separation(const Problem& p, const std::vector<const Vector*>& x0, FieldOf&& x0_field,
                              double tolerance = 0.0) {
  for (const AgentPair& pair : p.pairs) {
    const double d = (p.agents[pair.i].C * *x0[pair.i] - p.agents[pair.j].C * *x0[pair.j]).norm();
    if (d < p.d_safe - tolerance) throw_infeasible_start(pair, d, p.d_safe, x0_field(pair.j));
  }
}

}  // namespace turboadmm::detail
