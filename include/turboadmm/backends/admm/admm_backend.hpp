#pragma once
// TurboADMM (docs/design.md §4): the convexified QP decomposed by agents. Each ADMM iteration
// solves one qpOASES QP per agent (in parallel), projects every pair's consensus copies onto
// its pair set (in parallel) and updates the scaled duals. Plugged into the SQP loop as a
// QpBackend; its fixed point is the centralized QP's optimum.

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "turboadmm/backends/admm/agent_qp.hpp"
#include "turboadmm/backends/admm/consensus.hpp"
#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {
namespace detail {
class AdmmEngine;
}

// The ablation variants (docs/design.md §4.3).
enum class AdmmVariant {
  Base,      // qpOASES cold init() every ADMM iteration
  Hotstart,  // init() once, hotstart() after
  Turbo,     // Hotstart whose first init() starts at the Riccati (LQR) solution
};
const char* to_string(AdmmVariant variant);
// "base" / "hotstart" / "turbo"; throws InvalidInputError otherwise.
AdmmVariant admm_variant_from_string(const std::string& name);


struct AdmmSettings {
  AdmmVariant variant = AdmmVariant::Turbo;
  // Penalty ρ in this project's ½-scaled cost. The paper's cost has no ½, so its ρ = 25 is
  // ρ = 12.5 here. 5 took the fewest ADMM iterations on crossing-6/10/14
  // (bench_rho, docs/ablation.md); 12.5 with α = 1 is the paper's setting.
  double rho = 5.0;
  // 1.8: 12 % fewer iterations than 1.6 in the ADMM outer loop at crossing-14 (median of 20
  // seeds 790 vs 894, max 1,211 vs 3,750), 19 % at crossing-20, 8–10 % in the SQP loop; as
  // robust as 1.6 at crossing-28/29 (each fails 2–3 of 40 seeds there, different ones).
  double over_relaxation = 1.8;  // α ∈ (0, 2): x̂ = α C x + (1 − α) w
  // Stop when ‖C x − w‖∞ ≤ eps_abs + eps_rel·max(‖C x‖∞, ‖w‖∞) and
  //           ρ‖w − w_prev‖∞ ≤ eps_abs + eps_rel·ρ‖y‖∞ (Boyd et al. 2011 §3.3, inf-norm).
  double eps_abs = 1e-4;
  double eps_rel = 0.0;
  int max_iterations = 10000;  // per QP (one SQP iteration)
  double time_limit_s = std::numeric_limits<double>::infinity();  // per QP
  // OpenMP threads over agents and pairs, at most: setup() caps them at the cores
  // (omp_get_num_procs) and at max(agents, pairs); AdmmInfo::threads says what ran.
  // 0: as many as cores are free when setup() runs (cores minus the other runnable tasks,
  // /proc/stat procs_running; all cores where that is not available), at least 1.
  // Results are bitwise identical for any thread count.
  int threads = 1;
  PairProjection projection = PairProjection::HalfSpace;
  // ADMM meets the pair constraints only to its primal tolerance: the pair sets use
  // d_safe + margin so that the returned positions keep d_safe (m). Negative: automatic,
  // 2·√d_p·eps_abs, enough when eps_rel = 0 (each coordinate is within eps_abs of its copy).
  double collision_margin = -1.0;
  double margin(int position_dim) const;
  // Start each SQP iteration from the previous one's consensus and duals (when the SQP
  // linearizes around this backend's last solution).
  bool carry_over = true;
  // Turbo's exact shortcuts, tried in this order before qpOASES (both off = the paper's
  // TurboADMM, where Riccati only warm-starts the first qpOASES solve):
  //  - working_set_reuse (condensed form): the explicit solution maps of the last working sets
  //    (AgentQp::solve_by_working_set, affine in the consensus sum), then active-set steps on
  //    them (AgentQpOptions::predicted_working_sets); an answer is kept when it is primal
  //    feasible with correctly signed multipliers — then it is the exact optimum;
  //  - riccati_shortcut: the LQR solution, kept when it satisfies the boxes (the optimum with
  //    no active bound).
  // qpOASES (hotstart) runs only when the working set has to change.
  bool working_set_reuse = true;
  bool riccati_shortcut = true;
  bool record_history = true;  // residuals of every ADMM iteration in AdmmInfo::history
  AgentQpOptions qp;
  void validate() const;  // throws InvalidInputError
};

struct AdmmIterationRecord {
  double primal_residual = 0.0;
  double dual_residual = 0.0;
  long qp_iterations = 0;  // qpOASES working-set iterations of this ADMM iteration, all agents
  long maps_built = 0;     // working-set maps built (turbo; the agents' QPs answered without qpOASES need none)
};

struct AdmmInfo {
  Status status = Status::Unsolved;
  std::string message;
  int iterations = 0;            // ADMM iterations
  long qp_iterations = 0;        // qpOASES working-set iterations, summed over agents and iterations
  int hotstart_fallbacks = 0;    // failed hotstarts that were redone by a fresh init()
  long riccati_solutions = 0;    // agent QPs answered by the Riccati shortcut (no qpOASES call)
  long working_set_solutions = 0;  // agent QPs answered by the last working set (no qpOASES call)
  bool carried_over = false;     // started from the previous SQP iteration's consensus and duals
  double primal_residual = 0.0;  // ‖C x − w‖∞ at exit
  double dual_residual = 0.0;    // ρ‖w − w_prev‖∞ at exit
  double primal_tolerance = 0.0;
  double dual_tolerance = 0.0;
  double max_shortfall = 0.0;    // largest elastic slack left at the consensus (m; 0 for hard rows)
  // ADMM outer loop only (NonconvexAdmmSolver):
  int relinearizations = 0;      // times the pair normals were taken anew from the consensus
  int anderson_rejections = 0;   // accelerated points rejected by the safeguard
  long copy_changes = 0;         // pair copies that left or rejoined the consensus (active copies)
  long active_copies = 0;        // pair copies (pair, step) in the consensus at exit
  long unreachable_copies = 0;   // pair copies left out because their agents cannot meet there
  int polish_attempts = 0;       // active-set polishes tried (AdmmLoopSettings::polish)
  int polish_rounds = 0;         // QPs they solved exactly (one per re-linearization)
  bool polished = false;         // the solve ended at a polished point
  int threads = 1;               // threads that ran (AdmmSettings::threads after setup()'s cap)
  // The ADMM iteration after which the thread team went on with one thread, because it waited
  // more than it worked (another process holding a core; 0: never). Results are the same.
  int single_thread_from = 0;
  double agent_time_s = 0.0;     // agent QPs (qpOASES and Riccati), wall time
  double pair_time_s = 0.0;      // pair projections and dual updates
  double residual_time_s = 0.0;  // reduction and convergence test (ADMM loop: the whole serial part,
                                 // Anderson, period ends and the changes of the active copies too)
  double total_time_s = 0.0;     // the whole solve() call
  std::vector<AdmmIterationRecord> history;
};

class AdmmBackend final : public QpBackend {
 public:
  explicit AdmmBackend(AdmmSettings settings = {});  // throws InvalidInputError on bad settings
  ~AdmmBackend() override;

  std::string name() const override;  // the variant: "turbo", "hotstart" or "base"
  // Builds the per-agent qpOASES QPs and Riccati gains (the Hessian is fixed for a given ρ).
  void setup(const Problem& problem) override;
  // Keeps the agents' qpOASES objects, condensed Hessians, maps and Riccati recursions.
  void update(const Problem& problem) override;
  QpSolveResult solve(const Linearization& linearization, const Trajectory& linearization_point) override;

  const AdmmSettings& settings() const { return settings_; }
  const AdmmInfo& last_info() const { return info_; }
  const AdmmInfo* admm_info() const override { return &info_; }
  // Threads the solves run with after setup() (AdmmSettings::threads, capped); 0 before.
  int threads() const;

 private:
  AdmmSettings settings_;
  AdmmInfo info_;
  std::unique_ptr<detail::AdmmEngine> work_;
};

}  // namespace turboadmm
