// The observer (sqp/observer.hpp): called once per outer iteration with that iteration's
// figures, every observe_every ADMM iterations on request, able to stop a solve (status
// interrupted, the best checked iterate or a message that none passed), and an exception it
// throws reaches the caller of solve() — also from inside the ADMM loop's thread team.
#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "turboadmm/backends/admm/admm_backend.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/scenarios/crossing.hpp"
#include "turboadmm/solver.hpp"
#include "test_helpers.hpp"

namespace turboadmm {
namespace {

struct Seen {
  std::vector<SolveProgress> outer, admm;
  std::vector<long> admm_info_iterations;  // progress.admm->iterations at outer events
};

SolveObserver recorder(Seen& seen, int stop_at_outer = 0) {
  return [&seen, stop_at_outer](const SolveProgress& p) {
    if (p.event == ProgressEvent::OuterIteration) {
      seen.outer.push_back(p);
      seen.admm_info_iterations.push_back(p.admm ? p.admm->iterations : -1);
      EXPECT_NE(p.iteration, nullptr);
    } else {
      seen.admm.push_back(p);
      EXPECT_EQ(p.iteration, nullptr);
    }
    return stop_at_outer > 0 && p.event == ProgressEvent::OuterIteration && p.outer_iteration == stop_at_outer
               ? ObserverAction::Stop
               : ObserverAction::Continue;
  };
}

// Every outer iteration is seen once, in order, with the figures its history entry has.
void expect_matches_history(const Seen& seen, const SqpResult& r) {
  ASSERT_EQ(seen.outer.size(), r.history.size());
  for (size_t k = 0; k < r.history.size(); ++k) {
    EXPECT_EQ(seen.outer[k].outer_iteration, r.history[k].iteration);
    EXPECT_DOUBLE_EQ(seen.outer[k].objective, r.history[k].objective);
    EXPECT_DOUBLE_EQ(seen.outer[k].min_separation, r.history[k].min_separation);
    if (k > 0) EXPECT_GE(seen.outer[k].elapsed_s, seen.outer[k - 1].elapsed_s);
  }
}

TEST(Observer, SeesEveryPeriodOfTheAdmmLoopAndEveryKthIteration) {
  const Problem p = make_crossing(6, 0);
  SqpSettings s;
  s.observe_every = 7;
  Solver solver("turbo", s);
  solver.setup(p);
  Seen seen;
  solver.set_observer(recorder(seen));
  const SqpResult r = solver.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  expect_matches_history(seen, r);
  const long total = solver.admm_loop_info()->iterations;
  EXPECT_EQ(seen.outer.back().admm_iterations, total);
  // Every 7th iteration, except where a period ended there (that call is the period's).
  ASSERT_FALSE(seen.admm.empty());
  for (size_t k = 0; k < seen.admm.size(); ++k) {
    EXPECT_EQ(seen.admm[k].admm_iterations % 7, 0);
    if (k > 0) EXPECT_GT(seen.admm[k].admm_iterations, seen.admm[k - 1].admm_iterations);
  }
  EXPECT_LE(static_cast<long>(seen.admm.size()), total / 7);
  EXPECT_GE(static_cast<long>(seen.admm.size() + seen.outer.size()), total / 7);
  // The same solve without an observer: the observer changes nothing.
  Solver plain("turbo");
  plain.setup(p);
  const SqpResult unobserved = plain.solve();
  EXPECT_EQ(unobserved.iterations, r.iterations);
  EXPECT_DOUBLE_EQ(unobserved.objective, r.objective);
}

void expect_interrupted_honestly(const Problem& p, const SqpResult& r, const SqpSettings& s) {
  test::expect_honest_early_stop(p, r, s, Status::Interrupted, "stopped by the observer after");
}

TEST(Observer, StopsTheAdmmLoopWithALabelledResult) {
  const Problem p = make_crossing(6, 0);
  const SqpSettings s;
  Solver solver("turbo", s);
  solver.setup(p);
  const SqpResult full = solver.solve();
  ASSERT_EQ(full.status, Status::Solved);
  ASSERT_GT(full.iterations, 20);
  // Early (period 3): nothing collision-free yet. Late: the first period end whose iterate is
  // collision-free and within its boxes (the same run up to there), or a later one.
  int first_clean = 0;
  while (first_clean < full.iterations && full.history[first_clean].max_violation > 1e-7) ++first_clean;
  ASSERT_LT(first_clean + 1, full.iterations);
  ASSERT_GT(first_clean, 3);
  for (const int at : {3, first_clean + 1}) {
    Seen seen;
    solver.set_observer(recorder(seen, at));
    const SqpResult r = solver.solve();
    expect_interrupted_honestly(p, r, s);
    EXPECT_EQ(r.iterations, at);
    EXPECT_EQ(seen.outer.size(), static_cast<size_t>(at));  // no call after the stop's
    EXPECT_NE(r.message.find(at == 3 ? "no iterate passed" : "the best iterate that passes"), std::string::npos)
        << r.message;
  }
  solver.set_observer({});  // and without it, the next solve is the full one again
  EXPECT_EQ(solver.solve().iterations, full.iterations);
}

TEST(Observer, StopsTheSqpLoopBetweenQpsAndSeesTheBackendsAdmmInfo) {
  const Problem p = make_crossing(4, 2);
  SqpSettings s;
  s.outer = OuterLoop::Sqp;
  for (const char* spec : {"osqp", "turbo"}) {
    Solver solver(spec, s);
    solver.setup(p);
    Seen seen;
    solver.set_observer(recorder(seen, 2));
    const SqpResult r = solver.solve();
    expect_interrupted_honestly(p, r, s);
    EXPECT_EQ(r.iterations, 2) << spec;
    expect_matches_history(seen, r);
    for (size_t k = 0; k < seen.outer.size(); ++k) {
      if (std::string(spec) == "osqp") {
        EXPECT_EQ(seen.admm_info_iterations[k], -1);  // no ADMM info from a centralized backend
      } else {
        EXPECT_EQ(seen.admm_info_iterations[k], r.history[k].qp.iterations);  // that QP's own
      }
    }
  }
}

TEST(Observer, AnExceptionItThrowsReachesTheCallerAndTheSolverStaysUsable) {
  const Problem p = make_crossing(8, 1);
  AdmmSettings two;
  two.threads = 2;  // the observer runs inside the thread team
  SqpSettings s;
  s.observe_every = 3;
  Solver solver("turbo", two, s);
  solver.setup(p);
  int calls = 0;
  solver.set_observer([&calls](const SolveProgress& progress) {
    ++calls;
    if (progress.admm_iterations >= 30) throw std::runtime_error("observer gave up");
    return ObserverAction::Continue;
  });
  EXPECT_THROW(
      {
        try {
          solver.solve();
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "observer gave up");
          throw;
        }
      },
      std::runtime_error);
  const int calls_at_throw = calls;
  EXPECT_GE(calls_at_throw, 10);
  solver.set_observer({});
  const SqpResult r = solver.solve();
  EXPECT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_EQ(calls, calls_at_throw);
}

TEST(Observer, SettingsRejectANegativeInterval) {
  SqpSettings s;
  s.observe_every = -1;
  EXPECT_THROW(s.validate(), InvalidInputError);
}

}  // namespace
}  // namespace turboadmm
