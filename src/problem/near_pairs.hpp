#pragma once
// The pairs that can matter, found without visiting all N(N−1)/2 (internal). At a period end
// the loop tests which copies join or leave the consensus and measures the least clearance;
// over every pair and step that is O(N² T), the largest cost of a period at a few hundred
// agents. A uniform grid per step finds the pairs within a reach in O(N log N) per step: two
// positions closer than the cell size h lie in the same or adjacent cells (each coordinate's
// floor(x / h) differs by at most 1), so no pair within reach is missed.

#include <algorithm>
#include <cstdint>
#include <vector>

#include "common/position_columns.hpp"
#include "turboadmm/problem/problem.hpp"

namespace turboadmm::detail {

// From this many agents the loops over pairs search the grid (the same answers). Below, the
// scan of every pair is as cheap (measured, 1 thread, CPU time of a whole swaps-N solve, grid
// vs scan: N = 100 +6 %, 200 −5 %, 500 −15 %), and with 2 threads the scan runs in shares
// while the grid search is serial.
constexpr int kNearPairAgents = 200;

// The problem's listed pairs by their agents: (i, j) → index e in problem.pairs, or −1.
class PairIndex {
 public:
  explicit PairIndex(const Problem& problem);
  int find(int i, int j) const;  // i ≠ j, either order
  int num_pairs() const { return num_pairs_; }

 private:
  int agents_ = 0, num_pairs_ = 0;
  bool all_in_order_ = false;    // pairs == all_pairs(N): e in closed form, no storage
  std::vector<int> first_;       // partners of agent i (the smaller index): [first_[i], first_[i + 1])
  std::vector<int> partner_;     // sorted within each agent's range
  std::vector<int> index_;       // e of each partner_ entry
};

// Per step, the listed pairs whose positions are closer than `reach` (and some farther ones: the
// caller tests its own distance), each pair once per step.
class NearPairSearch {
 public:
  // positions[i]: agent i's column-major dp × steps array (column s is step s of the caller's).
  // visit(e, s, squared distance) for each such pair e and step s. Non-finite positions or
  // reach: every pair at every step (the grid needs finite cells).
  template <class Visit>
  void for_each(const PairIndex& index, const std::vector<const double*>& positions, int dp, int steps, double reach,
                Visit&& visit);

 private:
  struct Cell {
    std::int64_t key[3];
    int agent;
  };
  bool fill_cells(const std::vector<const double*>& positions, int dp, int s, double reach);
  std::vector<Cell> cells_;  // one per agent at the current step, sorted by key
};

// The least-clearance pair and step of `problem` over columns 0..steps−1 of `positions`
// (per agent, dp × steps): min_separation's answer exactly (the same pair and step on ties),
// from the pairs within max pair distance + `slack` only; false when no pair is that close
// (the caller then scans every pair: the minimum is elsewhere).
struct LeastClearance {
  double distance = 0.0, required = 0.0;
  int pair = -1, step = -1;
};
bool least_clearance_near(const Problem& problem, const PairIndex& index, const std::vector<const double*>& positions,
                          int steps, double slack, LeastClearance& out);

// ---- implementation of the template ----

template <class Visit>
void NearPairSearch::for_each(const PairIndex& index, const std::vector<const double*>& positions, int dp, int steps,
                              double reach, Visit&& visit) {
  const int n = static_cast<int>(positions.size());
  for (int s = 0; s < steps; ++s) {
    if (!fill_cells(positions, dp, s, reach)) {  // brute force at this step
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
          const int e = index.find(i, j);
          if (e < 0) continue;
          visit(e, s, column_distance_squared(positions[i], positions[j], dp, s));
        }
      continue;
    }
    // For each agent, the agents of its 3^dp neighbouring cells with a larger index: each
    // unordered pair once.
    const auto less = [](const Cell& a, const std::int64_t* key) {
      for (int k = 0; k < 3; ++k)
        if (a.key[k] != key[k]) return a.key[k] < key[k];
      return false;
    };
    const auto greater = [](const Cell& a, const std::int64_t* key) {
      for (int k = 0; k < 3; ++k)
        if (a.key[k] != key[k]) return a.key[k] > key[k];
      return false;
    };
    // The cells are sorted by key, so the three cells along the last axis in use are one
    // contiguous range: one binary search per row of cells (3^(dp−1) rows).
    const int last = dp - 1, rows = dp == 1 ? 1 : dp == 2 ? 3 : 9;
    for (const Cell& c : cells_) {
      for (int r = 0; r < rows; ++r) {
        std::int64_t low[3] = {c.key[0], c.key[1], c.key[2]};
        if (dp >= 2) low[0] += r % 3 - 1;
        if (dp == 3) low[1] += r / 3 - 1;
        std::int64_t high[3] = {low[0], low[1], low[2]};
        low[last] -= 1, high[last] += 1;
        for (auto it = std::lower_bound(cells_.begin(), cells_.end(), low, less);
             it != cells_.end() && !greater(*it, high); ++it) {
          if (it->agent <= c.agent) continue;  // each unordered pair once
          const int e = index.find(c.agent, it->agent);
          if (e < 0) continue;
          visit(e, s, column_distance_squared(positions[c.agent], positions[it->agent], dp, s));
        }
      }
    }
  }
}

}  // namespace turboadmm::detail
