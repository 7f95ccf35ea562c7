#pragma once
// One agent's ADMM subproblem (docs/design.md §4), solved by qpOASES (dense QProblem):
//
//   minimize ½ zᵀ H z + gᵀ z   subject to  lb ≤ z ≤ ub,  E z = e
//
// with z = [u_0, x_1, u_1, x_2, …, u_T−1, x_T] (the per-agent block of QpLayout), H built
// once from R and the state Hessians H_t, E z = e the dynamics rows x_t − A x_t−1 − B u_t−1 = 0
// (x_0 folded into e) and the boxes as bounds. Only g changes between calls, which is
// what makes qpOASES's hotstart pay. qpOASES stays out of this header.
//
// Two forms of the same QP are handed to qpOASES (docs/design.md §4.3):
//  - sparse:    the variables z above, the dynamics as nT equality rows (sparse matrices);
//  - condensed: the inputs only (x = φ + Γu eliminated), the state boxes as nT general rows.
//    Each working-set iteration then works on mT instead of (n+m)T variables.
// The interface (gradients, primal) is in z order for both.

#include <memory>
#include <string>
#include <vector>

#include "turboadmm/backends/admm/riccati.hpp"
#include "turboadmm/problem/status.hpp"

namespace turboadmm {

enum class AgentQpForm { Sparse, Condensed };
const char* to_string(AgentQpForm form);

// qpOASES option presets (Options::setToMPC / setToDefault / setToReliable).
enum class QpoasesPreset { Mpc, Default, Reliable };
const char* to_string(QpoasesPreset preset);  // "mpc" / "default" / "reliable"

struct AgentQpOptions {
  AgentQpForm form = AgentQpForm::Condensed;
  // Mpc: no refinement steps, no far bounds/ramping/flipping, termination tolerance ~2e-7 —
  // 20–35 % faster ADMM iterations than Default on crossing-14 with the same iterates.
  QpoasesPreset preset = QpoasesPreset::Mpc;
  int init_max_iterations = 1000;     // nWSR for init(): working-set changes allowed
  int hotstart_max_iterations = 200;  // nWSR for hotstart(); reaching it counts as a failed hotstart
  // Explicit solution maps kept per agent (condensed form, solve_by_working_set): the last
  // working sets qpOASES or a map ended in. ADMM's iterates move among a few of them.
  int working_set_maps = 4;
  // When no kept map answers: up to this many primal-dual active-set steps on the maps
  // (violated constraints join the working set, wrongly signed multipliers leave it, the new
  // working set's map is built and tried) before qpOASES runs. An answer carries the maps'
  // certificate, so this only saves qpOASES calls. 0: qpOASES at once. crossing-14, 3 seeds:
  // 8 steps cut qpOASES's working-set iterations 2,145 → 550 and the agents' time 126 → 80 µs
  // per ADMM iteration (12 steps: 479, no faster).
  int predicted_working_sets = 4;
  // When the steps do not answer either: Goldfarb & Idnani's dual active-set method on the
  // maps' factor, from the newest working set less its wrongly signed constraints (violated
  // constraints join one at a time, blocking multipliers leave; it cannot cycle), up to 4·mT
  // changes. Same certificate. crossing-14 x 5 seeds, 1 thread: 1,443 M -> 1,150 M instructions
  // (qpOASES's calls ~25 -> ~0 per run).
  bool dual_active_set = true;
};

// What one solve did. qpOASES counts an iteration for every working-set change and one for
// the final full step, so a hotstart that keeps its working set costs 1.
struct AgentQpOutcome {
  Status status = Status::Unsolved;
  int iterations = 0;        // working-set iterations used, the fallback's included
  bool fell_back = false;    // hotstart failed and a fresh init() solved the QP instead
  int qpoases_code = 0;      // qpOASES returnValue of the call that decided the status
  int maps_built = 0;        // working-set maps built by the call (solve_by_working_set)
};

class AgentQp {
 public:
  // state_hessians[t−1] = H_t (t = 1..T). The boxes, A, B, R and x0 come from `agent`.
  // `twin` (optional): an agent QP of the same form; where its A, B, R and state Hessians equal
  // these exactly (identical agents), its condensed Hessian and inverse are copied instead of
  // built. The result is the same QP either way.
  // `obstacle_steps` (optional): one general row per entry on x_t at that step t = 1..T, the
  // obstacle rows nᵀC x_t ≥ offset whose normals and offsets set_obstacle_rows gives (until
  // then 0 ≥ 0).
  AgentQp(const AgentModel& agent, int horizon, const std::vector<Matrix>& state_hessians,
          const AgentQpOptions& options = {}, const AgentQp* twin = nullptr,
          const std::vector<int>& obstacle_steps = {});
  ~AgentQp();
  AgentQp(AgentQp&&) noexcept;
  AgentQp& operator=(AgentQp&&) noexcept;

  int num_variables() const;
  int num_constraints() const;
  bool is_initialized() const;

  // BaseADMM: a cold init() from scratch, forgetting any previous working set.
  AgentQpOutcome solve_cold(const Vector& g);
  // HotstartADMM: hotstart() from the previous solution (init() at the first call). A
  // hotstart that fails or runs out of iterations is followed by a fresh init().
  AgentQpOutcome solve_hot(const Vector& g);
  // TurboADMM's first solve: init() started at the Riccati solution (primal, costates as the
  // dynamics multipliers, bound multipliers 0, working set = the dynamics equalities). The
  // condensed form has no dynamics rows: it starts at the Riccati inputs, all rows inactive.
  AgentQpOutcome solve_warm(const Vector& g, const RiccatiSolution& guess);
  // Working-set maps (condensed form; docs/design.md §4.3). The gradient is modelled as affine
  // in a parameter s (d × T, flattened by columns): zero on the inputs, h_t = h0_t + P s_t on
  // x_t (ADMM: h0 = −Q r, P = ρCᵀ, s the consensus sum Σ(y − w)). For a fixed working set the
  // solution and multipliers are affine in s; the maps of the last `working_set_maps` working
  // sets are kept. solve_by_working_set(s) returns Solved (0 iterations, the solution in
  // primal()/unpack()) when some map's answer is primal feasible with correctly signed
  // multipliers — then it is the exact optimum —, and Unsolved otherwise (the caller then runs
  // qpOASES, whose new working set joins the maps). Where no kept map answers, it first tries
  // AgentQpOptions::predicted_working_sets active-set steps on the maps. Never changes qpOASES's
  // state. Without a model (or in the sparse form) it always declines. Before any working set
  // is known (the first solve) the steps start from the empty one (the unconstrained optimum).
  void set_gradient_model(const Matrix& h0, const Matrix& P);
  // A control step's new start x0 and gradient offset h0 (n × T, the model's; ignored without a
  // model): everything the structure determines is kept — qpOASES's matrices and working set
  // (the next hotstart moves along the new bounds), the condensed Hessian and its inverse, the
  // working-set maps' factorizations. The QP is then the one an AgentQp built for this x0 and
  // h0 would solve.
  void update_parameters(const Vector& x0, const Matrix& h0);
  AgentQpOutcome solve_by_working_set(const Eigen::Ref<const Vector>& s);
  // … writing a Solved answer's states (n × (T+1), column 0 = x0) and inputs (m × T) straight
  // into the caller's matrices, as unpack() would (the ADMM engine's path: no copies).
  AgentQpOutcome solve_by_working_set(const Eigen::Ref<const Vector>& s, Matrix& states, Matrix& inputs);
  bool has_working_set() const;  // whether solve_by_working_set can answer at all (a model is set)
  int working_set_maps() const;  // maps held now

  // New state Hessians (same shapes; the rest of the QP unchanged). The working set of the
  // last solution, if there is one, is kept as the guess of the next solve, which
  // solve_from_kept_working_set() starts from: a small change of H rarely changes it. Where
  // qpOASES cannot start from it, a fresh init() follows (fell_back).
  void change_state_hessians(const AgentModel& agent, const std::vector<Matrix>& state_hessians);
  bool has_kept_working_set() const;
  AgentQpOutcome solve_from_kept_working_set(const Vector& g);

  // Obstacle rows (convexification/linearization.hpp, ObstacleRows): new unit normals on the
  // positions (d_p × rows) and offsets, row k keeping normals.col(k)ᵀ C x_t ≥ offsets[k]. As
  // with a Hessian change, the last working set is kept for the next solve
  // (solve_from_kept_working_set; solve_hot starts from it too) and the maps are rebuilt;
  // unchanged rows change nothing.
  int num_obstacle_rows() const;
  void set_obstacle_rows(const Matrix& normals, const Vector& offsets);
  // The last solution's multipliers of the obstacle rows (≥ 0; objective units per metre).
  const Vector& obstacle_multipliers() const;

  // The last solution, in z order, and qpOASES's multipliers [bounds (nV); rows (nC)] of the
  // form it solved, with qpOASES's sign convention H z + g = y_bounds + Eᵀ y_rows (sparse form:
  // the rows are the dynamics; condensed: the state boxes; then the obstacle rows).
  const Vector& primal() const;
  Vector dual() const;
  // Unpacked: states n × (T+1) (column 0 = x0), inputs m × T.
  void unpack(Matrix& states, Matrix& inputs) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// qpOASES's message for a returnValue, e.g. "RET_MAX_NWSR_REACHED"-like text.
std::string qpoases_message(int code);

}  // namespace turboadmm
