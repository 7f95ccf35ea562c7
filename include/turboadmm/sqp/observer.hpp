#pragma once
// A caller's view into a running solve, which can also stop it. The outer loops call the
// observer (Solver::set_observer) after every outer iteration — an SQP iteration, or a
// re-linearization period of the ADMM loop — and, with SqpSettings::observe_every = K > 0, after
// every K-th ADMM iteration of the ADMM loop, always from one thread between iterations.
// ObserverAction::Stop ends the solve there with status Interrupted: like a time limit, the
// best iterate that passed the problem's checks is returned, or the message says none did.
// An exception thrown by the observer stops the solve and is rethrown from solve().
//
//   solver.set_observer([](const turboadmm::SolveProgress& p) {
//     std::cerr << p.outer_iteration << ' ' << p.objective << '\n';
//     return p.elapsed_s > 0.5 ? turboadmm::ObserverAction::Stop : turboadmm::ObserverAction::Continue;
//   });

#include <functional>

namespace turboadmm {

enum class OuterLoop;
struct SqpIterationInfo;
struct AdmmInfo;

enum class ProgressEvent {
  OuterIteration,  // an outer iteration ended (its history entry is `iteration`)
  AdmmIterations,  // the ADMM loop's K-th ADMM iteration since the last call (observe_every)
};

struct SolveProgress {
  ProgressEvent event = ProgressEvent::OuterIteration;
  OuterLoop loop{};
  int outer_iteration = 0;    // outer iterations completed so far
  long admm_iterations = 0;   // ADMM iterations of this solve so far (ADMM backends; else 0)
  double elapsed_s = 0.0;     // since solve() began
  // The current iterate (the last QP solution, or the ADMM agents' trajectory), measured on the
  // problem: objective, its relative change from the last outer iteration, min separation (the
  // distance of the pair with the least clearance), min clearance (distance − pair distance)
  // and largest violation (collision shortfall, box excess, dynamics residual).
  double objective = 0.0, objective_change = 0.0, min_separation = 0.0, min_clearance = 0.0, max_violation = 0.0;
  double primal_residual = 0.0, dual_residual = 0.0;  // the ADMM run's now, or the last QP's
  double elastic_weight = 0.0;                        // μ of the pair rows (inf: hard rows)
  const SqpIterationInfo* iteration = nullptr;        // OuterIteration: the history entry just added
  // ADMM backends: the last QP's info (SQP loop) or this solve's so far (ADMM loop); else nullptr.
  const AdmmInfo* admm = nullptr;
};

enum class ObserverAction { Continue, Stop };

using SolveObserver = std::function<ObserverAction(const SolveProgress&)>;

}  // namespace turboadmm
