#pragma once
// Closed-loop MPC on the problem's own plant (issue "closed-loop MPC"): at every control step
// the solver gets the plant's state as x0 and the references advanced one step (update()),
// solves from its previous plan shifted one step (free tails re-planned, with the shifted duals
// in the ADMM loop), and the plant applies the first input of each agent's plan. A step whose solve is not `solved` —
// unless it stopped at SqpSettings::time_limit_s or at the per-step ADMM iteration budget with
// a plan that passes the problem's checks (the real-time modes: that plan is followed,
// labelled time_limit / max_iterations) — applies the previous plan's next input instead and
// is labelled a fallback. What the plant did — separation at the samples and between them,
// goals reached — is recomputed from its states, never taken from a solver. The plant may
// differ from the model (seeded disturbance, input-gain mismatch), and goals may change
// mid-run (MpcGoalEvent).
//
//   turboadmm::MpcSimulation sim("turbo", turboadmm::SqpSettings{}, turboadmm::MpcSettings{});
//   turboadmm::MpcResult r = sim.run(turboadmm::make_crossing(14));

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "turboadmm/problem/between_samples.hpp"
#include "turboadmm/problem/parameters.hpp"
#include "turboadmm/problem/status.hpp"
#include "turboadmm/sqp/sqp.hpp"

namespace turboadmm {

// From control step `step` on (0-based), agent `agent` is sent to `goal`: its reference becomes
// that state at every sample (a set-point). `goal` has the agent's n state entries, or its d_p
// position entries (the state C⁺·goal: zero velocity for a double integrator).
struct MpcGoalEvent {
  int step = 0;
  int agent = 0;
  Vector goal;
};

struct MpcSettings {
  int steps = 30;                 // control steps
  double disturbance = 0.0;       // std dev of the plant's additive state noise per step (0: none)
  std::uint64_t seed = 0;         // of the disturbance
  bool shift_references = true;   // references advance one step per control step (the last held)
  // The ADMM loop's duals at each step after the first; the SQP loop takes Zero only.
  DualStart duals = DualStart::ShiftedPrevious;
  double goal_tolerance = 0.1;    // m: an agent ends within this of its last reference position
  // The first, cold solve's time limit (s; inf: none): a controller plans before the agents move.
  // The steps after it take SqpSettings::time_limit_s.
  double first_solve_time_limit_s = std::numeric_limits<double>::infinity();
  // The real-time iteration: the ADMM loop's steps after the first stop after this many ADMM
  // iterations (0: none; they run to convergence); a plan that passes the checks is followed.
  int admm_iteration_budget = 0;
  // m: plan the pairs at d_safe + margin (the solver spec's collision_margin: turbo, hotstart,
  // base, osqp), judge the plant at d_safe — room for the disturbance and the mismatch.
  double safety_margin = 0.0;
  // The plant's input matrices B_i·(1 + δ_i), δ_i uniform in [−mismatch, mismatch] (seeded by
  // `seed`); the planner keeps the model's B_i.
  double model_mismatch = 0.0;
  std::vector<MpcGoalEvent> goal_events;
  // Each step's warm start: the shifted plan with every agent's free tail re-planned for the new
  // references (mpc/warm_start.hpp: TailReplanner, contacts within 1.25·(d + margin), d the largest pair distance).
  // Off: the shifted plan as it is.
  bool replan_tails = true;
  void validate() const;          // throws InvalidInputError
};

struct MpcStepRecord {
  int step = 0;                     // 0-based
  Status status = Status::Unsolved; // of the solve
  std::string message;              // the solve's, for a step that was not solved
  bool fallback = false;            // the previous plan's next input was applied (no usable plan)
  double step_time_s = 0.0;         // update() + solve(), wall (step 0: the first, cold solve)
  int outer_iterations = 0;         // SQP iterations or ADMM-loop periods
  long admm_iterations = 0;         // ADMM loop: its iterations (0 for the SQP loop)
  // Separations are the distance of the pair with the least clearance (distance − its pair
  // distance r_i + r_j; without radii the closest pair, clearance = distance − d_safe).
  double min_separation = 0.0;      // the plant's, at the step's end
  double min_clearance = 0.0;
  double between_min_separation = 0.0;  // the plant's, between this step's two samples (between_samples.hpp)
  double between_min_clearance = 0.0;
  double plan_min_separation = 0.0; // of the plan the solve returned
  double plan_min_clearance = 0.0;
};

struct MpcSummary {
  int steps = 0, solved_steps = 0, fallbacks = 0;
  int time_limited_steps = 0;       // stopped at the time limit or the ADMM iteration budget, plan followed
  bool interrupted = false;         // the step observer ended the run early
  // The first solve plans before the agents move (a controller starts from a plan): its time
  // stands apart; median, p99 and max are over the steps after it (0 when there are none).
  double first_step_time_s = 0.0;
  double median_step_time_s = 0.0, p99_step_time_s = 0.0, max_step_time_s = 0.0;
  double control_rate_hz = 0.0;     // 1 / p99 step time
  int collisions = 0;               // plant samples (pair, step) closer than their distance − collision_tolerance
  double min_separation = 0.0;      // the plant's, over all samples (the least-clearance pair's distance)
  double min_clearance = 0.0;       // … its clearance: distance − pair distance
  int collisions_between = 0;       // steps whose interval has a pair closer than that between the samples
  double min_separation_between = 0.0;  // the plant's, between the samples
  double min_clearance_between = 0.0;
  bool between_exact = false;       // along the exact motion (double integrators), else an estimate
  int goals_reached = 0;            // agents ending within goal_tolerance of their last reference position
  int agents = 0;
};

struct MpcResult {
  std::vector<MpcStepRecord> steps;
  Trajectory executed;  // the plant: per agent n × (steps + 1) states, m × steps inputs
  MpcSummary summary;
};

// Called after every control step with its record (from the running thread); Stop ends the run.
using MpcStepObserver = std::function<ObserverAction(const MpcStepRecord&)>;

class MpcSimulation {
 public:
  // `spec`, `settings`: as Solver's; throws InvalidInputError on bad settings (a safety margin
  // with a spec that has no collision_margin key, or sets it too, included).
  MpcSimulation(std::string spec, SqpSettings settings, MpcSettings mpc);
  // Validates `problem` and the goal events against it (InvalidInputError) and runs the closed
  // loop from its x0.
  MpcResult run(const Problem& problem, const MpcStepObserver& observer = {}) const;
  // The solver spec the planner runs (the safety margin written into it).
  const std::string& spec() const { return spec_; }

 private:
  std::string spec_;
  SqpSettings settings_;
  MpcSettings mpc_;
};

// A few lines for a terminal: steps, solved, fallbacks, step times, rate, collisions, goals.
std::string mpc_summary_text(const MpcResult& result);

}  // namespace turboadmm
