// The ADMM loops' thread team (src/common/iteration_team.hpp): every phase of an iteration sees
// everything the previous phase wrote, for any team size, including more threads than cores
// (where the barrier's yield is what lets the waited-for thread run).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "common/iteration_team.hpp"

namespace turboadmm::detail {
namespace {

struct PhaseLog {
  std::vector<int> agent_step, pair_step;
  std::atomic<int> violations{0};
  int before_calls = 0, agents_done_calls = 0, after_calls = 0;
};

void run_team(int threads, int agents, int pairs, int iterations, PhaseLog& log) {
  log.agent_step.assign(agents, 0);
  log.pair_step.assign(pairs, 0);
  run_iterations(
      threads, agents, pairs,
      [&](int k) {  // thread 0, before any agent of iteration k: the last iteration is complete
        ++log.before_calls;
        for (int s : log.pair_step) log.violations += s != k - 1;
      },
      [&](int i, int k) {
        log.violations += log.agent_step[i] != k - 1;
        log.agent_step[i] = k;
      },
      [&] { ++log.agents_done_calls; },
      [&](int e, int k) {  // every agent of iteration k is done
        for (int s : log.agent_step) log.violations += s != k;
        log.pair_step[e] = k;
      },
      [&](int k) {  // thread 0, after every pair of iteration k
        ++log.after_calls;
        for (int s : log.pair_step) log.violations += s != k;
        return k == iterations;
      });
}

TEST(IterationTeam, EveryPhaseSeesThePreviousOneForAnyTeamSize) {
  for (int threads : {1, 2, 3, 4}) {
    PhaseLog log;
    run_team(threads, 7, 21, 3000, log);
    EXPECT_EQ(log.violations.load(), 0) << threads << " threads";
    EXPECT_EQ(log.before_calls, 3000);
    EXPECT_EQ(log.agents_done_calls, 3000);
    EXPECT_EQ(log.after_calls, 3000);
    for (int s : log.agent_step) EXPECT_EQ(s, 3000);
    for (int s : log.pair_step) EXPECT_EQ(s, 3000);
  }
}

TEST(IterationTeam, MoreThreadsThanItemsLeavesSomeIdle) {
  PhaseLog log;
  run_team(4, 1, 2, 500, log);
  EXPECT_EQ(log.violations.load(), 0);
  EXPECT_EQ(log.agent_step[0], 500);
}

TEST(IterationTeam, StaticShareCoversEveryItemOnce) {
  for (int team = 1; team <= 5; ++team)
    for (int count : {0, 1, 4, 13}) {
      int covered = 0, expected_begin = 0;
      for (int tid = 0; tid < team; ++tid) {
        int begin = 0, end = 0;
        static_share(count, tid, team, begin, end);
        EXPECT_EQ(begin, expected_begin);
        EXPECT_LE(begin, end);
        covered += end - begin;
        expected_begin = end;
      }
      EXPECT_EQ(covered, count);
    }
}

}  // namespace
}  // namespace turboadmm::detail

namespace turboadmm::detail {
namespace {

// A team member kept off its core (here: sleeping in its share, as a thread does whose core
// another process holds) makes the others wait more than they work: the team goes solo within
// a few windows, thread 0 takes every item, and every phase still sees the previous one.
TEST(IterationTeam, ATeamThatWaitsMoreThanItWorksGoesSolo) {
  const int iterations = 60;
  std::vector<int> agent_step(2, 0), agent_thread(2, -1);
  std::atomic<int> violations{0};
  const int solo_after = run_iterations(
      2, 2, 2, [](int) {},
      [&](int i, int k) {
        violations += agent_step[i] != k - 1;
        agent_step[i] = k;
        agent_thread[i] = omp_get_thread_num();
        if (omp_get_thread_num() == 1) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      },
      [] {}, [&](int, int k) { for (int s : agent_step) violations += s != k; },
      [&](int k) { return k == iterations; });
  if (omp_get_max_threads() < 2 || omp_get_num_procs() < 2) GTEST_SKIP() << "no second thread here";
  EXPECT_EQ(violations.load(), 0);
  EXPECT_GE(solo_after, 2 * SoloRule::kWindow);  // two windows in a row, never on the first look
  EXPECT_LE(solo_after, 4 * SoloRule::kWindow);
  EXPECT_EQ(agent_step[1], iterations);
  EXPECT_EQ(agent_thread[1], 0);  // after going solo, thread 0 ran agent 1
}

// A balanced team never goes solo.
TEST(IterationTeam, ABalancedTeamStaysATeam) {
  if (omp_get_num_procs() < 2) GTEST_SKIP() << "one core: a team of two always waits";
  std::atomic<long> sink{0};
  const int solo_after = run_iterations(
      2, 2, 2, [](int) {},
      [&](int i, int) {
        double x = 1.0 + i;  // ~0.2 ms of latency-bound work per agent, both threads alike
        for (int r = 0; r < 20000; ++r) x = std::sqrt(x + r);
        sink += static_cast<long>(x);
      },
      [] {}, [](int, int) {}, [](int k) { return k == 40; });
  EXPECT_EQ(solo_after, 0);
}

}  // namespace
}  // namespace turboadmm::detail
