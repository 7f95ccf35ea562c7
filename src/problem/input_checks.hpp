#pragma once
// The entry checks that validate() and apply_parameters() share (internal): one message each,
// whichever field path names the offender.

#include <functional>
#include <string>
#include <vector>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

// Throws InvalidInputError(field, "entry (r, c) is nan; all entries must be finite").
void require_finite(const Matrix& m, const std::string& field);

// InvalidInputError(field, "infeasible start: agents i and j start d m apart, closer than …").
[[noreturn]] void throw_infeasible_start(const Problem& p, const AgentPair& pair, double distance,
                                         const std::string& field);
// "d_safe = 2" for a pair without radii, else "their radii's sum 0.5 + 1 = 1.5".
std::string pair_distance_words(const Problem& p, const AgentPair& pair);

// Throws that for the first pair of `p` whose starts x0[i], x0[j] (one per agent) are closer
// than their pair distance − tolerance, naming x0_field(j).
template <class FieldOf>
void require_start_separation(const Problem& p, const std::vector<const Vector*>& x0, FieldOf&& x0_field,
                              double tolerance = 0.0) {
  for (const AgentPair& pair : p.pairs) {
    const double d = (p.agents[pair.i].C * *x0[pair.i] - p.agents[pair.j].C * *x0[pair.j]).norm();
    if (d < p.pair_distance(pair) - tolerance) throw_infeasible_start(p, pair, d, x0_field(pair.j));
  }
}

// InvalidInputError(x0_field(i), "infeasible start: agent i starts … from obstacle k …") for the
// first agent whose start x0[i] is closer to an obstacle than its radius − tolerance.
void require_start_clear_of_obstacles(const Problem& p, const std::vector<const Vector*>& x0,
                                      const std::function<std::string(int)>& x0_field, double tolerance = 0.0);

// "obstacle 2 ('shelf')" or "obstacle 2".
std::string obstacle_words(const Problem& p, int obstacle);

}  // namespace turboadmm::detail
