#include "problem/near_pairs.hpp"

#include <cmath>
#include <limits>
#include <tuple>

namespace turboadmm::detail {

PairIndex::PairIndex(const Problem& problem) : agents_(problem.num_agents()) {
  const std::vector<AgentPair>& pairs = problem.pairs;
  num_pairs_ = static_cast<int>(pairs.size());
  const long long all = static_cast<long long>(agents_) * (agents_ - 1) / 2;
  if (static_cast<long long>(pairs.size()) == all) {  // the usual case: all_pairs' order?
    bool in_order = true;
    std::size_t e = 0;
    for (int i = 0; i < agents_ && in_order; ++i)
      for (int j = i + 1; j < agents_ && in_order; ++j, ++e) in_order = pairs[e].i == i && pairs[e].j == j;
    all_in_order_ = in_order;
    if (in_order) return;
  }
  first_.assign(static_cast<std::size_t>(agents_) + 1, 0);
  for (const AgentPair& p : pairs) ++first_[static_cast<std::size_t>(p.i) + 1];
  for (int i = 0; i < agents_; ++i) first_[i + 1] += first_[i];
  partner_.resize(pairs.size());
  index_.resize(pairs.size());
  std::vector<int> fill(first_.begin(), first_.end() - 1);
  for (int e = 0; e < num_pairs_; ++e) {
    const int slot = fill[pairs[e].i]++;
    partner_[slot] = pairs[e].j;
    index_[slot] = e;
  }
  for (int i = 0; i < agents_; ++i) {  // sort each range by partner, carrying the index along
    std::vector<std::pair<int, int>> range;
    for (int k = first_[i]; k < first_[i + 1]; ++k) range.emplace_back(partner_[k], index_[k]);
    std::sort(range.begin(), range.end());
    for (int k = first_[i]; k < first_[i + 1]; ++k) std::tie(partner_[k], index_[k]) = range[k - first_[i]];
  }
}

int PairIndex::find(int i, int j) const {
  if (i > j) std::swap(i, j);
  if (all_in_order_) {  // pairs (0, 1..N−1), (1, 2..N−1), …: agent i's block starts at i(2N − i − 1)/2
    const long long start = static_cast<long long>(i) * (2LL * agents_ - i - 1) / 2;
    return static_cast<int>(start + (j - i - 1));
  }
  const auto begin = partner_.begin() + first_[i], end = partner_.begin() + first_[i + 1];
  const auto it = std::lower_bound(begin, end, j);
  return it != end && *it == j ? index_[static_cast<std::size_t>(it - partner_.begin())] : -1;
}

bool NearPairSearch::fill_cells(const std::vector<const double*>& positions, int dp, int s, double reach) {
  // Cells must be finite integers: positions beyond ~1e15 cells (or non-finite) fall back.
  constexpr double kMaxCell = 1e15;
  if (!(reach > 0.0) || !std::isfinite(reach) || dp < 1 || dp > 3) return false;
  cells_.resize(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    Cell& c = cells_[i];
    c.agent = static_cast<int>(i);
    for (int k = 0; k < 3; ++k) {
      if (k >= dp) {
        c.key[k] = 0;
        continue;
      }
      const double cell = std::floor(positions[i][dp * s + k] / reach);
      if (!(std::abs(cell) < kMaxCell)) return false;
      c.key[k] = static_cast<std::int64_t>(cell);
    }
  }
  std::sort(cells_.begin(), cells_.end(), [](const Cell& a, const Cell& b) {
    return std::tie(a.key[0], a.key[1], a.key[2], a.agent) < std::tie(b.key[0], b.key[1], b.key[2], b.agent);
  });
  return true;
}

bool least_clearance_near(const Problem& problem, const PairIndex& index, const std::vector<const double*>& positions,
                          int steps, double slack, LeastClearance& out) {
  const double reach = problem.max_pair_distance() + slack;
  // The least clearance over the visited (pair, step)s, ties to the smaller pair index, then the
  // earlier step: min_separation's serial order (per pair its first closest step, then the first
  // pair at the least clearance). A pair beyond reach has clearance ≥ slack: only closer count.
  out = LeastClearance{};
  double best = slack;
  bool found = false;
  NearPairSearch search;
  search.for_each(index, positions, problem.position_dim(), steps, reach, [&](int e, int s, double d2) {
    const double required = problem.pair_distance(problem.pairs[static_cast<std::size_t>(e)]);
    const double distance = std::sqrt(d2), clearance = distance - required;
    const bool earlier = found && clearance == best && std::tie(e, s) < std::tie(out.pair, out.step);
    if (clearance < best || earlier) {
      best = clearance;
      out = {distance, required, e, s};
      found = true;
    }
  });
  return found;
}

}  // namespace turboadmm::detail
