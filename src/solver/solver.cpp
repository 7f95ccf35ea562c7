#include "turboadmm/solver.hpp"

#include "turboadmm/backends/registry.hpp"
#include "turboadmm/errors.hpp"
#include "sqp/outer_loop_common.hpp"

namespace turboadmm {

OuterLoop resolve_outer_loop(OuterLoop requested, bool admm_backend) {
  if (requested == OuterLoop::Auto) return admm_backend ? OuterLoop::Admm : OuterLoop::Sqp;
  if (requested == OuterLoop::Admm && !admm_backend)
    throw InvalidInputError("sqp.outer", "the ADMM outer loop needs an ADMM solver (turbo, hotstart or base)");
  return requested;
}

Solver::Solver(const std::string& spec, SqpSettings settings) { build(make_backend(spec), std::move(settings)); }

Solver::Solver(const std::string& spec, const AdmmSettings& admm, SqpSettings settings) {
  build(make_backend(spec, admm), std::move(settings));
}

Solver::Solver(std::unique_ptr<QpBackend> backend, SqpSettings settings) {
  if (!backend) throw InvalidInputError("backend", "no QP backend given");
  build(std::move(backend), std::move(settings));
}

Solver::~Solver() = default;

void Solver::build(std::unique_ptr<QpBackend> backend, SqpSettings settings) {
  settings.validate();
  const auto* admm = dynamic_cast<const AdmmBackend*>(backend.get());
  requested_threads_ = admm ? admm->settings().threads : 1;
  sqp_admm_backend_ = admm;
  if (resolve_outer_loop(settings.outer, admm != nullptr) == OuterLoop::Admm)
    admm_ = std::make_unique<NonconvexAdmmSolver>(admm->settings(), std::move(settings)), sqp_admm_backend_ = nullptr;
  else
    sqp_ = std::make_unique<SqpSolver>(std::move(backend), std::move(settings));
}

void Solver::setup(const Problem& problem) { sqp_ ? sqp_->setup(problem) : admm_->setup(problem); }
void Solver::update(const ProblemParameters& parameters) { sqp_ ? sqp_->update(parameters) : admm_->update(parameters); }
void Solver::set_time_limit(double seconds) { sqp_ ? sqp_->set_time_limit(seconds) : admm_->set_time_limit(seconds); }
void Solver::update_settings(const SqpSettings& settings) {
  settings.validate();
  if (settings.outer != OuterLoop::Auto && settings.outer != outer_loop())
    throw InvalidInputError("settings.outer", std::string("the solver runs the ") + to_string(outer_loop()) +
                                              " loop (fixed at construction), not " + to_string(settings.outer));
  SqpSettings s = settings;
  s.outer = outer_loop();
  sqp_ ? sqp_->update_settings(s) : admm_->update_settings(s);
}
void Solver::set_observer(SolveObserver observer) {
  sqp_ ? sqp_->set_observer(std::move(observer)) : admm_->set_observer(std::move(observer));
}
SqpResult Solver::solve() { return sqp_ ? sqp_->solve() : admm_->solve(); }
SqpResult Solver::solve(const Trajectory& guess) { return sqp_ ? sqp_->solve(guess) : admm_->solve(guess); }
SqpResult Solver::solve(const Trajectory& guess, DualStart duals) {
  if (!sqp_) return admm_->solve(guess, duals);
  if (duals != DualStart::Zero)
    return detail::invalid_result(sqp_->backend_name(), "duals: the SQP loop carries no duals between solves (DualStart::Zero only)");
  return sqp_->solve(guess);
}
OuterLoop Solver::outer_loop() const { return sqp_ ? OuterLoop::Sqp : OuterLoop::Admm; }
std::string Solver::backend_name() const { return sqp_ ? sqp_->backend_name() : admm_->name(); }
const Problem& Solver::problem() const { return sqp_ ? sqp_->problem() : admm_->problem(); }
const SqpSettings& Solver::settings() const { return sqp_ ? sqp_->settings() : admm_->settings(); }
int Solver::threads() const {
  if (admm_) return admm_->threads();
  return sqp_admm_backend_ ? sqp_admm_backend_->threads() : 1;
}
const AdmmInfo* Solver::admm_loop_info() const { return admm_ ? &admm_->last_info() : nullptr; }

}  // namespace turboadmm
