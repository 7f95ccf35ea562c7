// The ADMM loops' thread team (src/common/iteration_team.hpp): every phase of an iteration sees
// everything the previous phase wrote, for any team size, including more threads than cores
// (where the barrier's yield is what lets the waited-for thread run).
#include <gtest/gtest.h>
#include <pthread.h>
#include <time.h>

#include <cstdio>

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
      threads, agents, [pairs] { return pairs; },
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

// after()'s loops on the task board: every item of every task runs exactly once, after the
// iteration's pairs and before the next iteration's agents, whatever the team size; with a
// team, the waiting members take shares (thread 1 runs some).
TEST(IterationTeam, TheTaskBoardRunsEveryShareOnceInsideTheSerialPart) {
  for (int threads : {1, 2, 3}) {
    TaskBoard board;
    constexpr int kItems = 37, kIterations = 300;
    std::vector<int> runs(kItems, 0), last_iteration(kItems, 0);
    std::atomic<int> violations{0}, on_other_threads{0};
    run_iterations(
        threads, 3, [] { return 2; }, [](int) {}, [](int, int) {}, [] {}, [](int, int) {},
        [&](int k) {
          board.run(kItems, [&](int share, int first, int last) {
            int begin = 0, end = 0;
            share_bounds(kItems, share, loop_shares(kItems), begin, end);
            violations += begin != first || end != last;
            for (int e = first; e < last; ++e) {
              violations += last_iteration[e] != k - 1;
              last_iteration[e] = k;
              ++runs[e];
            }
            if (omp_get_thread_num() != 0) ++on_other_threads;
          });
          for (int e = 0; e < kItems; ++e) violations += last_iteration[e] != k;  // all done on return
          return k == kIterations;
        },
        NoPreparation{}, NoPreparation{}, &board);
    EXPECT_EQ(violations.load(), 0) << threads << " threads";
    for (int e = 0; e < kItems; ++e) EXPECT_EQ(runs[e], kIterations) << "item " << e;
    if (threads == 1) {
      EXPECT_EQ(on_other_threads.load(), 0);
    }
    std::printf("%d threads: %d shares ran on other threads than 0\n", threads, on_other_threads.load());
  }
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

// The machine's busy CPU time (s) from /proc/stat's first line (all but idle and iowait; ticks
// of 1/100 s), −1 where it cannot be read; and this process's CPU time.
double machine_busy_seconds() {
  std::FILE* f = std::fopen("/proc/stat", "r");
  if (f == nullptr) return -1.0;
  unsigned long long v[8] = {};
  const int n = std::fscanf(f, "cpu %llu %llu %llu %llu %llu %llu %llu %llu", &v[0], &v[1], &v[2], &v[3], &v[4],
                            &v[5], &v[6], &v[7]);
  std::fclose(f);
  if (n < 5) return -1.0;
  unsigned long long busy = 0;
  for (int k = 0; k < n; ++k)
    if (k != 3 && k != 4) busy += v[k];  // idle, iowait
  return static_cast<double>(busy) / 100.0;
}

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Another runnable task on the team's cores (a spinning thread of this process) makes the team
// go solo — at its start, from the machine's load figure, or within a few windows once it
// waits more than it works or its members are kept off their cores — and every phase still
// sees the previous one.
TEST(IterationTeam, AnotherTaskOnTheTeamsCoresMakesItGoSolo) {
  if (omp_get_num_procs() != 2 || runnable_tasks() < 0) GTEST_SKIP() << "needs 2 cores and /proc/loadavg";
  constexpr int kIterations = 500;
  std::atomic<bool> spin{true};
  std::thread other([&] {
    while (spin.load(std::memory_order_relaxed)) {
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  // How much of a core the spinner really took during the run: the scheduler may leave it
  // waiting for most of it, and then the team has its cores and need not go solo.
  clockid_t spinner_clock;
  ASSERT_EQ(pthread_getcpuclockid(other.native_handle(), &spinner_clock), 0);
  const auto cpu_ns = [&] {
    timespec ts{};
    clock_gettime(spinner_clock, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
  };
  const auto process_ns = [] {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
  };
  const double spinner_start = cpu_ns(), process_start = process_ns();
  const auto wall_start = std::chrono::steady_clock::now();
  std::atomic<long> sink{0};
  std::atomic<int> violations{0};
  std::vector<int> agent_step(2, 0);
  int agent1_on_thread0 = 0;
  const int solo_after = run_iterations(
      2, 2, [] { return 2; }, [](int) {},
      [&](int i, int k) {
        violations += agent_step[i] != k - 1;
        double x = 1.0 + i;
        for (int r = 0; r < 20000; ++r) x = std::sqrt(x + r);
        sink += static_cast<long>(x);
        agent_step[i] = k;
        if (i == 1 && omp_get_thread_num() == 0) ++agent1_on_thread0;
      },
      [] {}, [&](int, int k) { for (int s : agent_step) violations += s != k; },
      [](int k) { return k == kIterations; });
  const double wall = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - wall_start).count();
  const double spinner_share = (cpu_ns() - spinner_start) / wall;
  // The three threads' CPU time in cores: above 2, the "2 cores" had more to give (seen on a
  // 2-vCPU VM: 2.5), nobody was kept off a core and the team rightly stays.
  const double cores_used = (process_ns() - process_start) / wall;
  spin = false;
  other.join();
  EXPECT_EQ(violations.load(), 0);
  EXPECT_EQ(agent_step[0], kIterations);
  EXPECT_EQ(agent_step[1], kIterations);
  if (spinner_share >= 0.3 && cores_used <= 2.1) {  // the spinner took a real share of 2 cores: crowded
    EXPECT_GE(solo_after, 1) << "spinner's share of a core " << spinner_share;
    EXPECT_GE(agent1_on_thread0, kIterations / 2) << "spinner's share of a core " << spinner_share;
  }
  std::printf("spinner share %.2f, cores used %.2f, solo after %d, agent 1 on thread 0: %d of %d\n", spinner_share,
              cores_used, solo_after, agent1_on_thread0, kIterations);
}

// A balanced team stays a team: if its start looks like waiting (a new thread placed on a busy
// core for its first milliseconds), the team is tried again and stays. Most iterations of
// agent 1 (thread 1's share) run on thread 1.
TEST(IterationTeam, ABalancedTeamStaysATeam) {
  if (omp_get_num_procs() < 2) GTEST_SKIP() << "one core: a team of two always waits";
  const int iterations = 400;
  std::atomic<long> sink{0};
  int on_thread_1 = 0;
  // Other processes' CPU time during the run (the machine's busy time from /proc/stat minus this
  // process's): a test running beside this one (ctest -j2) crowds the team, which then rightly
  // goes solo; "stays a team" is asserted only on a machine the others left quiet.
  const double busy_start = machine_busy_seconds(), own_start = process_cpu_seconds();
  const auto wall_start = std::chrono::steady_clock::now();
  run_iterations(
      2, 2, [] { return 2; }, [](int) {},
      [&](int i, int) {
        double x = 1.0 + i;  // ~0.2 ms of latency-bound work per agent, both threads alike
        for (int r = 0; r < 20000; ++r) x = std::sqrt(x + r);
        sink += static_cast<long>(x);
        if (i == 1 && omp_get_thread_num() == 1) ++on_thread_1;
      },
      [] {}, [](int, int) {}, [&](int k) { return k == iterations; });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const double others = (machine_busy_seconds() - busy_start) - (process_cpu_seconds() - own_start);
  std::printf("other processes: %.2f cores; agent 1 on thread 1: %d of %d\n", others / wall, on_thread_1, iterations);
  if (busy_start < 0.0 || others / wall < 0.3) {
    EXPECT_GE(on_thread_1, iterations * 3 / 4);
  }
}

}  // namespace
}  // namespace turboadmm::detail
