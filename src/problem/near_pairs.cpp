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
  struct Hit {
    int pair, step;
    double d2;
  };
  std::vector<Hit> hits;
  NearPairSearch search;
  search.for_each(index, positions, problem.position_dim(), steps, reach,
                  [&](int e, int s, double d2) { hits.push_back({e, s, d2}); });
  // Per pair its closest step (the first at the minimum), then the least clearance, ties to the
  // first pair in problem.pairs: min_separation's serial order.
  std::sort(hits.begin(), hits.end(),
            [](const Hit& a, const Hit& b) { return std::tie(a.pair, a.step) < std::tie(b.pair, b.step); });
  out = LeastClearance{};
  double best = slack;  // a pair beyond reach has clearance ≥ slack: only closer ones count
  bool found = false;
  for (std::size_t k = 0; k < hits.size();) {
    const int e = hits[k].pair;
    double d2 = std::numeric_limits<double>::infinity();
    int step = -1;
    for (; k < hits.size() && hits[k].pair == e; ++k)
      if (hits[k].d2 < d2) d2 = hits[k].d2, step = hits[k].step;
    const double distance = std::sqrt(d2), required = problem.pair_distance(problem.pairs[e]);
    if (distance - required < best) {
      best = distance - required;
      out = {distance, required, e, step};
      found = true;
    }
  }
  return found;
}

}  // namespace turboadmm::detail
