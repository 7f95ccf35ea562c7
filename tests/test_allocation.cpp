// No heap allocation in the ADMM loop's steady state (ProxSuite and PIQP enforce the same): a
// counting operator new, read at every iteration's end by the solver's iteration probe.
// What may allocate, and is excluded by name: an iteration whose agents entered qpOASES
// (qpOASES's hotstart allocates its work vectors) or built a working-set map (a new working
// set), the period ends every K iterations and the iteration after them (re-linearization,
// copy changes, Hessian rebuilds), and the final iteration (the stop's checks copy the
// trajectory). Every other iteration must allocate nothing, and there must be many of them.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "turboadmm/turboadmm.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace turboadmm {
namespace {

struct CountedSolve {
  SqpResult result;
  AdmmInfo info;
  std::vector<long> allocations;  // per ADMM iteration (index k − 1)
};

CountedSolve solve_counting(const Problem& p, int threads, bool between_samples = false) {
  AdmmSettings admm;
  admm.threads = threads;
  SqpSettings settings;
  settings.between_samples = between_samples;  // the two-row pair step and the chord rules
  NonconvexAdmmSolver solver(admm, settings);
  solver.setup(p);
  CountedSolve c;
  c.allocations.reserve(20000);  // the probe itself must not allocate
  long last = 0;
  solver.set_iteration_probe([&](int) {
    const long now = g_allocations.load(std::memory_order_relaxed);
    c.allocations.push_back(now - last);
    last = now;
  });
  last = g_allocations.load(std::memory_order_relaxed);
  c.result = solver.solve();
  c.info = solver.last_info();
  return c;
}

TEST(Allocation, SteadyAdmmIterationsAllocateNothing) {
  const int K = SqpSettings{}.admm_loop.relinearize_every;
  for (const int threads : {1, 2}) {
    for (const int n : {6, 14, -6}) {  // −6: crossing-6 with sub-sample constraints
      SCOPED_TRACE("crossing-" + std::to_string(std::abs(n)) + ", threads " + std::to_string(threads) +
                   (n < 0 ? ", between samples" : ""));
      const CountedSolve c = solve_counting(make_crossing(std::abs(n), 0), threads, n < 0);
      ASSERT_EQ(c.result.status, Status::Solved) << c.result.message;
      ASSERT_EQ(c.allocations.size(), c.info.history.size());
      int steady = 0, allocating = 0;
      for (size_t k0 = 0; k0 + 1 < c.allocations.size(); ++k0) {  // the last iteration: the stop's checks
        const int k = static_cast<int>(k0) + 1;
        const AdmmIterationRecord& h = c.info.history[k0];
        if (h.qp_iterations > 0 || h.maps_built > 0 || k % K == 0 || k % K == 1) continue;
        ++steady;
        if (c.allocations[k0] != 0) {
          ++allocating;
          ADD_FAILURE() << "ADMM iteration " << k << " allocated " << c.allocations[k0] << " times";
          if (allocating > 5) return;
        }
      }
      // Most of the run is steady: the check covers it, not a handful of iterations.
      EXPECT_GE(steady, static_cast<int>(c.allocations.size()) / 2) << c.allocations.size() << " iterations";
    }
  }
}

// The probe sees every iteration, so the count above is per iteration indeed.
TEST(Allocation, TheProbeSeesEveryIteration) {
  const CountedSolve c = solve_counting(make_crossing(4, 0), 1);
  ASSERT_EQ(c.result.status, Status::Solved);
  EXPECT_EQ(static_cast<int>(c.allocations.size()), c.info.iterations);
  long total = 0;
  for (long a : c.allocations) total += a;
  EXPECT_GT(total, 0);  // the counter counts: the transient does allocate (qpOASES, maps)
}

}  // namespace
}  // namespace turboadmm
