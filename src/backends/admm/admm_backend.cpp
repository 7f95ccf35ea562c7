#include "turboadmm/backends/admm/admm_backend.hpp"

#include <algorithm>
#include <sstream>

#include "backends/admm/admm_engine.hpp"
#include "common/iteration_team.hpp"
#include "common/stopwatch.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

AdmmBackend::AdmmBackend(AdmmSettings settings) : settings_(std::move(settings)) { settings_.validate(); }
AdmmBackend::~AdmmBackend() = default;

std::string AdmmBackend::name() const { return to_string(settings_.variant); }

int AdmmBackend::threads() const { return work_ ? work_->threads() : 0; }

void AdmmBackend::setup(const Problem& problem) {
  work_ = std::make_unique<detail::AdmmEngine>(problem, settings_);
  info_ = AdmmInfo{};
  info_.threads = work_->threads();
}

void AdmmBackend::update(const Problem& problem) {
  if (!work_ || &work_->problem() != &problem) return setup(problem);
  work_->update_parameters();
}

QpSolveResult AdmmBackend::solve(const Linearization& lin, const Trajectory& point) {
  const detail::Stopwatch t_total;
  QpSolveResult result;
  info_ = AdmmInfo{};
  if (!work_) {
    info_.status = result.info.status = Status::InvalidInput;
    info_.message = result.info.solver_status = "solve() called before setup()";
    return result;
  }
  detail::AdmmEngine& w = *work_;
  const AdmmSettings& s = settings_;
  const int N = w.num_agents();
  info_.carried_over = s.carry_over && w.is_last_solution(point);
  if (!info_.carried_over) w.reset_consensus(lin, point);
  const bool fresh = !info_.carried_over;
  info_.threads = w.threads();

  int failed_agent = -1;
  detail::PhaseClock phases(t_total);
  detail::AdmmConvergence conv;
  const auto after = [&](int k) {
    phases.pairs_done();
    info_.iterations = k;
    const detail::AgentTally tally = w.tally_agents();
    tally.add_to(info_);
    failed_agent = tally.failed_agent;
    conv = w.reduce_residuals();
    if (s.record_history) info_.history.push_back({conv.primal, conv.dual, tally.qp_iterations, tally.maps_built});
    bool stop = true;
    if (failed_agent >= 0) {
      info_.status = w.agent_failure_status(failed_agent);
      info_.message = w.agent_failure_message(failed_agent, k);
    } else if (conv.converged()) {
      info_.status = Status::Solved;
    } else if (k >= s.max_iterations) {
      info_.status = Status::MaxIterations;
      info_.message = "ADMM iteration limit (" + std::to_string(s.max_iterations) + ") reached";
    } else if (t_total.seconds() > s.time_limit_s) {
      info_.status = Status::TimeLimit;
      info_.message = "ADMM time limit reached";
    } else {
      stop = false;
    }
    phases.iteration_done(info_);
    return stop;
  };
  const int solo_after = detail::run_iterations(
      w.threads(), N, [&] { return w.active_pair_count(); }, [](int) {},
      [&](int i, int k) { w.update_agent(i, fresh && k == 1); }, [&] { phases.agents_done(); },
      [&](int slot, int) { w.update_active_pair(slot, lin); }, after);

  conv.record_exit(info_);
  info_.single_thread_from = solo_after;
  if (info_.status == Status::Solved) info_.message = "converged";

  result.info.status = info_.status;
  result.info.solver_status = info_.message;
  result.info.iterations = info_.iterations;
  result.info.inner_iterations = info_.qp_iterations;
  result.info.hotstart_fallbacks = info_.hotstart_fallbacks;
  result.info.primal_residual = info_.primal_residual;
  result.info.dual_residual = info_.dual_residual;
  if (failed_agent < 0) {
    result.trajectory = w.agent_trajectory();
    result.info.objective = objective(w.problem(), result.trajectory);
    w.set_last_solution(result.trajectory);
  } else {
    w.set_last_solution(Trajectory{});
  }
  info_.total_time_s = t_total.seconds();
  result.info.solve_time_s = info_.total_time_s;
  return result;
}

}  // namespace turboadmm
