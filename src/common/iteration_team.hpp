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
// A team on a crowded machine goes solo. Every kWindow iterations thread 0 looks at the team's
// own clocks and at the machine's runnable tasks (/proc/loadavg): when the team waited more
// than it worked, or its members were off their cores (wall time minus thread CPU time) for a
// quarter of theirs, while another task was runnable on its cores (a member kept off its core:
// each wait is a scheduler slice), twice in a row, thread 0 goes on alone and the others sleep;
// once cores are free again (twice in a row), the team comes back. Where the load cannot be
// read, the team is tried again after 128 iterations alone, then 256, 512, … Results do not
// change (the partition never changes them); run_iterations returns the first iteration the
// team went solo after (0: never).

#include <omp.h>

#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "common/loop_runner.hpp"

namespace turboadmm::detail {

// Where parked threads sleep: on a condition variable, woken by thread 0 when the team changes
// or the run stops. A timed sleep woke each parked thread every few tens of microseconds, and
// on a machine with no core to spare every wake-up took the core from thread 0 (2 threads ran
// 1.4× the one-thread time with one core busy).
class Parking {
 public:
  // Sleeps until changed() returns true (checked under the lock, so no wake-up is lost).
  template <class Changed>
  void sleep_until(Changed changed) {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock, changed);
  }
  // Publishes a change made by `publish` (under the lock) and wakes every sleeper.
  template <class Publish>
  void announce(Publish publish) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      publish();
    }
    wake_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable wake_;
};

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#endif
}

// One step of a wait: pause instructions for the first kSpinsBeforeYield steps (~5-20 µs, longer
// than a quiet phase skew), then yield the core to whoever is runnable.
constexpr int kSpinsBeforeYield = 2000;
inline void spin_or_yield(int spin) {
  if (spin < kSpinsBeforeYield)
    cpu_relax();
  else
    std::this_thread::yield();
}

class SpinYieldBarrier {
 public:
  void reset(int members) { members_ = members; }
  void wait() {
    wait([] { return false; });
  }
  // … calling poll() while it waits (the task board's help); poll() returns whether it worked,
  // which starts the spin count afresh.
  template <class Poll>
  void wait(Poll poll) {
    if (members_ <= 1) return;
    const unsigned generation = generation_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == members_) {
      arrived_.store(0, std::memory_order_relaxed);
      generation_.fetch_add(1, std::memory_order_release);  // publishes the reset and the phase's writes
      return;
    }
    for (int spin = 0; generation_.load(std::memory_order_acquire) == generation; ++spin) {
      if (poll())
        spin = 0;
      else
        spin_or_yield(spin);
    }
  }

 private:
  int members_ = 1;
  alignas(64) std::atomic<int> arrived_{0};
  alignas(64) std::atomic<unsigned> generation_{0};
};

// Loops of the serial part (after()) handed to the team's members while they wait at the
// iteration's last barrier (LoopRunner, common/loop_runner.hpp): thread t < team runs shares
// t, t + team, … of the task; thread 0 returns once every member reported its shares done, and
// posts no new task before, so a member that sees a task late still reads that task. Alone (a
// team of 1, or a solo stretch), every share runs on thread 0.
class TaskBoard : public LoopRunner {
 public:
  // Thread 0, before after(): the members waiting at the last barrier from now on.
  void set_team(int team) { team_ = team; }
  void run(int count, FunctionRef<void(int, int, int)> body) override {
    if (team_ <= 1 || loop_shares(count) <= 1) {
      run_shares(count, 0, 1, body);
      return;
    }
    count_ = count;
    body_ = &body;
    done_.store(0, std::memory_order_relaxed);
    epoch_.fetch_add(1, std::memory_order_release);  // publishes count_, body_ and the caller's writes
    run_shares(count, 0, team_, body);
    for (int spin = 0; done_.load(std::memory_order_acquire) < team_ - 1; ++spin) spin_or_yield(spin);
  }
  // Member tid ≥ 1 of the team, while waiting: its shares of a task it has not run yet.
  bool help(int tid, unsigned& seen) {
    const unsigned e = epoch_.load(std::memory_order_acquire);
    if (e == seen) return false;
    seen = e;
    run_shares(count_, tid, team_, *body_);
    done_.fetch_add(1, std::memory_order_release);  // publishes the shares' writes
    return true;
  }
  unsigned epoch() const { return epoch_.load(std::memory_order_acquire); }

 private:
  int team_ = 1, count_ = 0;
  const FunctionRef<void(int, int, int)>* body_ = nullptr;
  alignas(64) std::atomic<unsigned> epoch_{0};
  alignas(64) std::atomic<int> done_{0};
};

// [begin, end) of `count` items for thread `tid` of `team`: contiguous blocks, as schedule(static).
inline void static_share(int count, int tid, int team, int& begin, int& end) {
  share_bounds(count, tid, team, begin, end);
}

// Per thread: its work and barrier-wait time in the current window (ns), one cache line each.
// Atomic: thread 0 reads and clears them while a thread may still be adding its last wait
// (an estimate is all the rule needs).
struct alignas(64) TeamClock {
  std::atomic<long long> work{0}, wait{0};
  std::atomic<long long> off{0};  // wall time the thread was not on a core (wall − its CPU time)
  void add(long long work_ns, long long wait_ns) {
    work.fetch_add(work_ns, std::memory_order_relaxed);
    wait.fetch_add(wait_ns, std::memory_order_relaxed);
  }
};

// This thread's CPU time (ns): with the wall clock, the time another task held its core. Spinning
// at a barrier counts as CPU time, so only being kept off the core shows.
inline long long thread_cpu_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

// Runnable tasks on the machine now (the fourth field of /proc/loadavg, "running/total"),
// −1 where it cannot be read. No allocation (read into a stack buffer).
inline int runnable_tasks() {
  const int fd = ::open("/proc/loadavg", O_RDONLY);
  if (fd < 0) return -1;
  char buf[128];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return -1;
  buf[n] = '\0';
  const char* slash = std::strchr(buf, '/');
  if (slash == nullptr) return -1;
  const char* p = slash;
  while (p > buf && p[-1] >= '0' && p[-1] <= '9') --p;
  return p == slash ? -1 : std::atoi(p);
}

// When the team goes solo and when it is tried again (see the header comment). Thread 0 calls
// decide() in after(k), every other thread at a barrier or parked.
class TeamRule {
 public:
  static constexpr int kWindow = 2;       // iterations between two looks
  static constexpr int kFirstProbe = 128;  // without /proc/loadavg: iterations alone before a try (then doubling)
  static constexpr long long kOffCoreShare = 4;  // crowded: members off their cores ≥ 1/4 of their time
  static constexpr long long kLongWindowNs = 4000000;  // a long window: 4 ms of each member's time
  static constexpr long long kSoloLookNs = 1000000;    // alone: the load figure at most every 1 ms
  explicit TeamRule(int cores) : cores_(cores) {}
  void joined(int k, std::vector<TeamClock>& clocks) {
    start_ = k;
    strikes_ = 0;
    long_work_ = long_wait_ = long_off_ = 0;
    for (TeamClock& c : clocks) {
      c.work.store(0, std::memory_order_relaxed);
      c.wait.store(0, std::memory_order_relaxed);
      c.off.store(0, std::memory_order_relaxed);
    }
  }
  // The team size from iteration k + 1 on: `team` (no change), 1 (solo) or `full` (the team again).
  int decide(int k, int team, int full, std::vector<TeamClock>& clocks) {
    if ((k - start_) % kWindow != 0) return team;
    long long work = 0, wait = 0, off = 0;
    for (TeamClock& c : clocks) {
      work += c.work.exchange(0, std::memory_order_relaxed);
      wait += c.wait.exchange(0, std::memory_order_relaxed);
      off += c.off.exchange(0, std::memory_order_relaxed);
    }
    // The load figure costs a file read (~10 µs on a VM: a fifth of a quiet iteration), so it
    // is read only where it decides: when the team's own clocks look crowded, and alone at
    // most once per kSoloLookNs.
    int running = kNotRead;
    const auto load = [&] {
      if (running == kNotRead) running = runnable_tasks();
      return running;
    };
    // Our own threads are runnable now: the team's members spin at the barrier; alone, only
    // thread 0 (the parked ones sleep).
    const auto others = [&] { return load() - (team > 1 ? team : 1); };
    bool change = false;
    if (team > 1) {
      // A team that waited more than it worked while another task was runnable on its cores.
      // Each alone misleads: an unbalanced window (one agent in qpOASES, the others on their
      // maps) waits as much, and so does the team's start; the load figure now and then counts
      // a task that is gone the next microsecond. Without the load figure, waiting alone decides
      // (the first window, the team's start, aside).
      // Waiting is what the others see of a member kept off its core; the member itself sees
      // its core taken (the thread that shares a core with the other task works slowly and
      // hardly waits, so waiting alone can miss it when that member is thread 0).
      // Not crowded, neither rule changes anything (wait > work is crowded): no load figure needed.
      const bool crowded = wait > work || off * kOffCoreShare > work + wait;
      if (crowded) change = load() >= 0 ? others() > cores_ - team : k - start_ > kWindow && wait > work;
      // The scheduler shares a core in slices of milliseconds, far longer than two iterations:
      // a member kept off its core for one slice in every few leaves most short windows clean
      // (never two crowded ones in a row). A long window (≥ kLongWindowNs per member) sees it.
      long_work_ += work, long_wait_ += wait, long_off_ += off;
      if (long_work_ + long_wait_ >= team * kLongWindowNs) {
        const bool long_crowded = long_wait_ > long_work_ || long_off_ * kOffCoreShare > long_work_ + long_wait_;
        if (long_crowded && load() >= 0 && others() > cores_ - team) strikes_ = 1, change = true;  // decides now
        long_work_ = long_wait_ = long_off_ = 0;
      }
    } else {
      const Clock::time_point now = Clock::now();
      if (now - last_solo_look_ < std::chrono::nanoseconds(kSoloLookNs)) return team;  // strikes kept
      last_solo_look_ = now;
      if (load() >= 0)
        change = others() <= cores_ - full;  // cores free for the whole team again
      else
        change = k >= probe_at_;  // no load figure: try the team again now and then
    }
    strikes_ = change ? strikes_ + 1 : 0;
    if (strikes_ < 2) return team;
    if (team == 1) {
      joined(k, clocks);  // the team again, its clocks from zero
      return full;
    }
    strikes_ = 0;
    start_ = k;
    long_work_ = long_wait_ = long_off_ = 0;
    probe_at_ = k + backoff_;
    backoff_ *= 2;
    return 1;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr int kNotRead = -2;  // runnable_tasks() gives −1 where it cannot read
  int cores_;
  int start_ = 0, strikes_ = 0, backoff_ = kFirstProbe, probe_at_ = 0;
  Clock::time_point last_solo_look_{};
  long long long_work_ = 0, long_wait_ = 0, long_off_ = 0;  // the long window so far
};

// The optional preparation phase: when prepare_pending() (read by every thread at an
// iteration's start; after() may change it), prepare(slot, k) runs over the pair slots before
// the agents, with a barrier after it.
struct NoPreparation {
  bool operator()() const { return false; }
  void operator()(int, int) const {}
};

// pair_count() is read at every pair phase: after() may change it (the active pairs).
// `board` (optional): after() may hand loops to the waiting members through it.
template <class Before, class Agent, class AgentsDone, class PairCount, class Pair, class After,
          class PreparePending = NoPreparation, class Prepare = NoPreparation>
int run_iterations(int threads, int num_agents, PairCount pair_count, Before before, Agent agent,
                   AgentsDone agents_done, Pair pair, After after, PreparePending prepare_pending = {},
                   Prepare prepare = {}, TaskBoard* board = nullptr) {
  using Clock = std::chrono::steady_clock;
  SpinYieldBarrier barrier;
  Parking parking;
  std::atomic<bool> stop{false};
  // Team changes (thread 0, in after()): members and the iteration the team starts again at,
  // then the epoch, which the others watch. A thread may see a change late (descheduled):
  // the epoch tells it that one happened, members and rejoin_at what holds now.
  std::atomic<int> epoch{0}, members{1}, rejoin_at{0};
  int full = 1, solo_after = 0;
  std::vector<TeamClock> clocks;
  const int cores = omp_get_num_procs();
  TeamRule rule(cores);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
#pragma omp single
    {
      full = omp_get_num_threads();  // what OpenMP gave, never more than asked
      members.store(full, std::memory_order_relaxed);
      barrier.reset(full);
      clocks = std::vector<TeamClock>(full);
      rule.joined(0, clocks);
    }
    // (implicit barrier of single: every thread sees the reset)
    const int tid = omp_get_thread_num();
    const int m0 = members.load(std::memory_order_relaxed);
    int team = tid == 0 || m0 > 1 ? m0 : 0, seen = 0;  // team 0: parked
    int a0 = 0, a1 = 0, e0 = 0, e1 = 0;
    const auto share = [&] { static_share(num_agents, tid, team, a0, a1); };
    if (team > 0) share();
    Clock::time_point mark = Clock::now(), cpu_wall_mark = mark;
    long long cpu_mark = thread_cpu_ns();
    // Once per window (team members only): the wall time this thread spent off its core since
    // the last look (a thread's CPU clock is a system call, ~1.4 µs on a VM).
    const auto clock_off_core = [&](int k) {
      if (team <= 1 || k % TeamRule::kWindow != 0) return;
      const Clock::time_point now = Clock::now();
      const long long cpu = thread_cpu_ns();
      const long long wall = std::chrono::duration_cast<std::chrono::nanoseconds>(now - cpu_wall_mark).count();
      clocks[tid].off.fetch_add(std::max(0LL, wall - (cpu - cpu_mark)), std::memory_order_relaxed);
      cpu_wall_mark = now;
      cpu_mark = cpu;
    };
    unsigned board_seen = board != nullptr ? board->epoch() : 0;  // tasks posted before this thread ran: none
    // A wait, with `help`: the last barrier's, where the member runs its shares of thread 0's
    // tasks (their time counts as work, not as waiting, for the team rule).
    const auto timed_wait = [&](bool help) {
      if (team <= 1) return;
      const Clock::time_point arrived = Clock::now();
      long long helped_ns = 0;
      if (help && board != nullptr && tid > 0) {
        barrier.wait([&] {
          if (board->epoch() == board_seen) return false;
          const Clock::time_point start = Clock::now();
          board->help(tid, board_seen);
          helped_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
          return true;
        });
      } else {
        barrier.wait();
      }
      const Clock::time_point left = Clock::now();
      clocks[tid].add(std::chrono::duration_cast<std::chrono::nanoseconds>(arrived - mark).count() + helped_ns,
                      std::chrono::duration_cast<std::chrono::nanoseconds>(left - arrived).count() - helped_ns);
      mark = left;
    };
    // Before iteration k: follow the team's changes; parked threads sleep (not spin: the core is
    // contended) until the team changes or the run stops (Parking). False once it has stopped.
    const auto follow_team = [&](int& k) {
      for (;;) {
        if (stop.load(std::memory_order_acquire)) return false;
        const int e = epoch.load(std::memory_order_acquire);
        if (e != seen) {
          seen = e;
          const int m = members.load(std::memory_order_relaxed);
          if (tid == 0) {
            team = m;
          } else if (m == 1) {
            team = 0;
          } else {
            team = m;
            k = std::max(k, rejoin_at.load(std::memory_order_relaxed));  // perhaps after a solo stretch it never saw
          }
          if (team > 0) share();
          mark = cpu_wall_mark = Clock::now();
          cpu_mark = thread_cpu_ns();
        }
        if (team > 0) return true;
        parking.sleep_until([&] {
          return stop.load(std::memory_order_acquire) || epoch.load(std::memory_order_acquire) != seen;
        });
      }
    };
    for (int k = 1; follow_team(k); ++k) {
      if (prepare_pending()) {
        static_share(pair_count(), tid, team, e0, e1);
        for (int e = e0; e < e1; ++e) prepare(e, k);
        timed_wait(false);
      }
      if (tid == 0) before(k);
      for (int i = a0; i < a1; ++i) agent(i, k);
      timed_wait(false);
      if (tid == 0) agents_done();
      static_share(pair_count(), tid, team, e0, e1);
      for (int e = e0; e < e1; ++e) pair(e, k);
      timed_wait(false);
      if (tid == 0) {
        if (board != nullptr) board->set_team(team);
        const bool done = after(k);
        const int next = done || full == 1 ? team : rule.decide(k, team, full, clocks);
        if (next != team) {
          if (next == 1 && solo_after == 0) solo_after = k;
          parking.announce([&] {
            rejoin_at.store(k + 1, std::memory_order_relaxed);
            members.store(next, std::memory_order_relaxed);
            epoch.fetch_add(1, std::memory_order_release);  // parked threads wake on it
          });
        }
        if (done) parking.announce([&] { stop.store(true, std::memory_order_release); });
      }
      clock_off_core(k);  // before the last wait: thread 0 reads the clocks in the next after()
      timed_wait(true);  // every thread sees `stop`, the team change and what after() changed
    }
  }
  return solo_after;
}

}  // namespace turboadmm::detail
