#pragma once
// The threads of an ADMM loop (docs/design.md §4): one OpenMP team for the whole solve, agents
// and pairs split statically, and our own barrier between the phases of an iteration.
//
// Why not OpenMP's barriers: on a machine where another process keeps a core busy, libgomp's
// waiting thread spins through its whole scheduler slice while the thread it waits for sits
// off the core, so every barrier costs a slice (milliseconds; crossing-14 on 2 threads took
// 9–49 s instead of 0.3 s, docs/design.md §4.2). SpinYieldBarrier spins for a few
// microseconds, the wait of a quiet machine, then yields the core to whoever is runnable,
// which is the thread it waits for.
//
// One iteration: thread 0 runs before(k); every thread runs its share of agent(i, k); barrier;
// thread 0 runs agents_done(); every thread runs its share of pair(e, k); barrier; thread 0 runs
// after(k), which returns true to stop; barrier. Three barriers, and the partition never
// depends on timing, so results are bitwise identical for any thread count. before(k) has no
// barrier of its own: the other threads start their agents meanwhile, so it may only read
// what the agent updates read (the ADMM loop's Anderson start() gathers the pair state).
// agents_done() likewise runs beside the other threads' pair updates.
//
// A team that waits more than it works goes solo: every thread times its work and its barrier
// waits; when, over two windows of kWindow iterations in a row, the team's summed waits exceed
// its summed work (a thread kept off its core by another process: each wait is a scheduler
// slice), thread 0 finishes the run alone and the others leave. Results do not change (the
// partition never changes them); run_iterations returns the iteration the team went solo
// after (0: never).

#include <omp.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace turboadmm::detail {

class SpinYieldBarrier {
 public:
  void reset(int members) { members_ = members; }
  void wait() {
    if (members_ <= 1) return;
    const unsigned generation = generation_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == members_) {
      arrived_.store(0, std::memory_order_relaxed);
      generation_.fetch_add(1, std::memory_order_release);  // publishes the reset and the phase's writes
      return;
    }
    for (int spin = 0; generation_.load(std::memory_order_acquire) == generation; ++spin) {
      if (spin < kSpins) {
        relax();
      } else {
        std::this_thread::yield();
      }
    }
  }

 private:
  static constexpr int kSpins = 2000;  // pause instructions: ~5-20 µs, longer than a quiet phase skew
  static void relax() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#endif
  }
  int members_ = 1;
  alignas(64) std::atomic<int> arrived_{0};
  alignas(64) std::atomic<unsigned> generation_{0};
};

// [begin, end) of `count` items for thread `tid` of `team`: contiguous blocks, as schedule(static).
inline void static_share(int count, int tid, int team, int& begin, int& end) {
  begin = static_cast<int>(static_cast<long>(count) * tid / team);
  end = static_cast<int>(static_cast<long>(count) * (tid + 1) / team);
}

// Per thread: its work and barrier-wait time in the current window (ns), one cache line each.
// Atomic: thread 0 reads and clears them while a thread may still be adding its last wait
// (an estimate is all the rule needs).
struct alignas(64) TeamClock {
  std::atomic<long long> work{0}, wait{0};
  void add(long long work_ns, long long wait_ns) {
    work.fetch_add(work_ns, std::memory_order_relaxed);
    wait.fetch_add(wait_ns, std::memory_order_relaxed);
  }
};

// Whether a team spends more time waiting than working (see the header comment).
class SoloRule {
 public:
  static constexpr int kWindow = 4;
  // Thread 0, in after(k) of iteration k, all others at a barrier: true to go solo.
  bool should_go_solo(int k, std::vector<TeamClock>& clocks) {
    if (k % kWindow != 0) return false;
    long long work = 0, wait = 0;
    for (TeamClock& c : clocks) {
      work += c.work.exchange(0, std::memory_order_relaxed);
      wait += c.wait.exchange(0, std::memory_order_relaxed);
    }
    strikes_ = wait > work ? strikes_ + 1 : 0;
    return strikes_ >= 2;
  }

 private:
  int strikes_ = 0;
};

template <class Before, class Agent, class AgentsDone, class Pair, class After>
int run_iterations(int threads, int num_agents, int num_pairs, Before before, Agent agent, AgentsDone agents_done,
                   Pair pair, After after) {
  using Clock = std::chrono::steady_clock;
  SpinYieldBarrier barrier;
  bool stop = false;
  int members = 1, solo_after = 0;
  std::vector<TeamClock> clocks;
  SoloRule rule;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
#pragma omp single
    {
      members = omp_get_num_threads();  // what OpenMP gave, never more than asked
      barrier.reset(members);
      clocks = std::vector<TeamClock>(members);
    }
    // (implicit barrier of single: every thread sees the reset)
    const int tid = omp_get_thread_num();
    int team = members;
    int a0, a1, e0, e1;
    static_share(num_agents, tid, team, a0, a1);
    static_share(num_pairs, tid, team, e0, e1);
    Clock::time_point mark = Clock::now();
    const auto timed_wait = [&] {
      if (team <= 1) return;
      const Clock::time_point arrived = Clock::now();
      barrier.wait();
      const Clock::time_point left = Clock::now();
      clocks[tid].add(std::chrono::duration_cast<std::chrono::nanoseconds>(arrived - mark).count(),
                      std::chrono::duration_cast<std::chrono::nanoseconds>(left - arrived).count());
      mark = left;
    };
    for (int k = 1; !stop; ++k) {
      if (tid == 0) before(k);
      for (int i = a0; i < a1; ++i) agent(i, k);
      timed_wait();
      if (tid == 0) agents_done();
      for (int e = e0; e < e1; ++e) pair(e, k);
      timed_wait();
      if (tid == 0) {
        stop = after(k);
        if (!stop && team > 1 && rule.should_go_solo(k, clocks)) members = 1, solo_after = k;
      }
      timed_wait();  // every thread sees `stop`, `members` and what after() changed
      if (members != team) {  // solo from here: thread 0 takes every agent and pair
        if (tid >= members) break;
        team = members;
        static_share(num_agents, tid, team, a0, a1);
        static_share(num_pairs, tid, team, e0, e1);
      }
    }
  }
  return solo_after;
}

}  // namespace turboadmm::detail
