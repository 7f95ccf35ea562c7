#pragma once
// Loops that serial code may hand to the thread team (internal). The ADMM loop's serial part
// (docs/design.md §4) visits every pair at its period ends, O(N² T) at N = 50: on one thread
// that is the part two threads cannot halve. LoopRunner::run(count, body) calls
// body(begin, end) on shares of [0, count) — on the waiting team's threads where it can — and
// returns when every share is done. Shares are contiguous and in order, their bounds fixed by
// count and the share count alone, so a body that writes only its items' outputs (and per-share
// results the caller reduces in share order) gives the same result however the shares ran.

#include <type_traits>
#include <utility>

namespace turboadmm::detail {

// A non-owning reference to a callable (no allocation): valid while the callable lives.
template <class Signature>
class FunctionRef;

template <class R, class... Args>
class FunctionRef<R(Args...)> {
 public:
  template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, FunctionRef>>>
  FunctionRef(F&& f)  // NOLINT: implicit, as a function parameter
      : object_(const_cast<void*>(static_cast<const void*>(&f))),
        call_([](void* o, Args... a) -> R { return (*static_cast<std::remove_reference_t<F>*>(o))(std::forward<Args>(a)...); }) {}
  R operator()(Args... a) const { return call_(object_, std::forward<Args>(a)...); }

 private:
  void* object_;
  R (*call_)(void*, Args...);
};

// The shares of `count` items: a function of count alone (never of the team), so that per-share
// results are the same on any thread count.
constexpr int kLoopShares = 8;
inline int loop_shares(int count) { return count < kLoopShares ? count : kLoopShares; }

// [begin, end) of share s of `shares` over `count` items.
inline void share_bounds(int count, int s, int shares, int& begin, int& end) {
  begin = static_cast<int>(static_cast<long>(count) * s / shares);
  end = static_cast<int>(static_cast<long>(count) * (s + 1) / shares);
}

// Runs share s's body(s, begin, end), every share of loop_shares(count), on the calling thread.
inline void run_shares(int count, int first_share, int stride, FunctionRef<void(int, int, int)> body) {
  const int n = loop_shares(count);
  for (int s = first_share; s < n; s += stride) {
    int begin = 0, end = 0;
    share_bounds(count, s, n, begin, end);
    body(s, begin, end);
  }
}

class LoopRunner {
 public:
  virtual ~LoopRunner() = default;
  // body(share, begin, end) for every share s < loop_shares(count); returns when all are done.
  virtual void run(int count, FunctionRef<void(int, int, int)> body) { run_shares(count, 0, 1, body); }
};

// The serial runner: every share on the calling thread.
inline LoopRunner& serial_runner() {
  static LoopRunner runner;
  return runner;
}

}  // namespace turboadmm::detail
