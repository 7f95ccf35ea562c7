#pragma once
// The front door: one solver for the nonconvex multi-agent problem, whichever outer loop
// convexifies it (SqpSettings::outer) — the SQP loop over any QP backend, or the ADMM loop that
// re-linearizes inside one ADMM run (the default for the ADMM backends).
//
//   turboadmm::Solver solver("turbo");          // or "osqp", "turbo:threads=2", …
//   solver.setup(problem);
//   turboadmm::SqpResult result = solver.solve();

#include <memory>
#include <string>

#include "turboadmm/nonconvex_admm/nonconvex_admm.hpp"
#include "turboadmm/sqp/sqp.hpp"

namespace turboadmm {

class Solver {
 public:
  // `spec`: a solver spec (backends/registry.hpp). Throws InvalidInputError on a bad spec or
  // settings (OuterLoop::Admm with a centralized solver included), SolverUnavailableError when
  // the backend cannot run here.
  explicit Solver(const std::string& spec, SqpSettings settings = {});
  // `admm`: the starting point of an ADMM spec's settings (an error with a centralized spec).
  Solver(const std::string& spec, const AdmmSettings& admm, SqpSettings settings);
  // The SQP loop over a caller's backend.
  Solver(std::unique_ptr<QpBackend> backend, SqpSettings settings);
  ~Solver();
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  void setup(const Problem& problem);  // as SqpSolver::setup
  // A control step's new parameters (x0, references) for the same structure: as
  // SqpSolver::update / NonconvexAdmmSolver::update (InvalidInputError, nothing changed, on bad
  // parameters or before setup()).
  void update(const ProblemParameters& parameters);
  SqpResult solve();                   // from the reference
  SqpResult solve(const Trajectory& initial_guess);
  // … with the duals of the last solve (the ADMM loop; DualStart). The SQP loop starts each
  // QP from its backend's own warm start and takes DualStart::Zero only (other values: an
  // invalid_input result).
  SqpResult solve(const Trajectory& initial_guess, DualStart duals);

  OuterLoop outer_loop() const;  // the loop that runs (Sqp or Admm, never Auto)
  std::string backend_name() const;
  const Problem& problem() const;
  const SqpSettings& settings() const;
  void set_time_limit(double seconds);  // the next solves' SqpSettings::time_limit_s (> 0, inf: none)
  // The next solves' settings (iteration limits, tolerances, time limit, …), validated first
  // (InvalidInputError, nothing changed). The outer loop is fixed at construction: `settings`
  // cannot change (`settings.outer`: Auto or the loop that runs). memory_limit_bytes is read by setup() only.
  void update_settings(const SqpSettings& settings);
  // The next solves' observer (sqp/observer.hpp: per outer iteration, and every
  // SqpSettings::observe_every ADMM iterations of the ADMM loop; it can stop the solve). Empty: none.
  void set_observer(SolveObserver observer);
  // The ADMM loop's info over its whole last solve; nullptr for the SQP loop.
  const AdmmInfo* admm_loop_info() const;
  // ADMM solvers: threads requested (AdmmSettings::threads) and running after setup()'s cap.
  // Centralized solvers: 1 and 1.
  int requested_threads() const { return requested_threads_; }
  int threads() const;

 private:
  void build(std::unique_ptr<QpBackend> backend, SqpSettings settings);
  std::unique_ptr<SqpSolver> sqp_;
  std::unique_ptr<NonconvexAdmmSolver> admm_;
  const AdmmBackend* sqp_admm_backend_ = nullptr;  // the SQP loop's backend, if it is ADMM
  int requested_threads_ = 1;
};

// Which loop `settings.outer` means for a backend of this kind (Auto resolved).
OuterLoop resolve_outer_loop(OuterLoop requested, bool admm_backend);

}  // namespace turboadmm
