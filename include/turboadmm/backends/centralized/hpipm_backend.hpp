#pragma once
// HPIPM (structure-exploiting interior point, C library from the casadi wheel, with that wheel's
// GENERIC BLASFEO: portable, slower than a tuned build) on the centralized QP in HPIPM's OCP QP
// form (docs/design.md §3): stages t = 0..T, the state of a stage is the stacked x_t of all agents
// (Σ n_i), its input the stacked u_t (Σ m_i, none at t = T); block-diagonal dynamics, cost and
// boxes; the pair rows of step t are the general constraints (C rows, D = 0) of stage t,
// lg = d_safe with the upper side masked out (ug_mask = 0), followed by the obstacle rows of
// step t (stage-local on x_t, lg = their offsets, ug masked; hard also when the pair rows are
// soft, centralized_qp.hpp). x_0 is eliminated: stage 0 has no
// state and A·x0 is its dynamics offset b_0 (or, eliminate_initial_state = false, a stage-0
// state box lbx = ubx = x0).

#include <memory>
#include <string>

#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {

// HPIPM's predefined IPM settings (enum hpipm_mode): SPEED_ABS is the absolute formulation
// (exit on the complementarity measure, residuals only at exit), the others the relative one
// with more iterative refinement and a more stable factorization towards ROBUST.
enum class HpipmMode { SpeedAbs, Speed, Balance, Robust };

const char* to_string(HpipmMode mode);                 // "speed_abs", "speed", "balance", "robust"
HpipmMode hpipm_mode_from_string(const std::string& name);  // throws InvalidInputError

struct HpipmSettings {
  HpipmMode mode = HpipmMode::Balance;  // d_ocp_qp_ipm_arg_set_default(mode), then the values below
  // HPIPM's own defaults are 15 / 15 / 30 / 100 by mode; with them SPEED stops at MAX_ITER from
  // crossing-2 and BALANCE on crossing-6 and -14 (BALANCE needs 26–31 iterations per QP here).
  int max_iterations = 100;
  // Initial barrier parameter: HPIPM's default (it uses 100 for ROBUST); 10 took ~3% fewer
  // iterations than 100 on crossing-2..14.
  double mu0 = 10.0;
  double tol_stat = 1e-8;               // exit tolerances, inf-norms of the stationarity,
  double tol_eq = 1e-8;                 // equality (dynamics), inequality and complementarity
  double tol_ineq = 1e-8;               // residuals
  double tol_comp = 1e-8;
  // Start HPIPM from the linearization point's inputs and states (HPIPM warm_start = 1,
  // primal only). Off: HPIPM's own initialization each SQP iteration. On, BALANCE took 2.4–4×
  // fewer IPM iterations for the same answers (crossing-14 SQP: 194 instead of 474).
  bool warm_start = false;
  // true: stage 0 has no state (nx_0 = 0) and A·x0 goes into b_0. false: stage 0 carries the
  // stacked x_0, fixed by a box lbx = ubx = x0 (HPIPM's examples). Same answers in the relative
  // modes, but with the box SPEED_ABS diverges from crossing-4 on (the x_0 multipliers blow up)
  // and the stage-0 stationarity residual dominates HPIPM's res_stat.
  bool eliminate_initial_state = true;
  void validate() const;  // throws InvalidInputError
};

class HpipmBackend final : public QpBackend {
 public:
  explicit HpipmBackend(HpipmSettings settings = {});
  ~HpipmBackend() override;
  std::string name() const override { return "hpipm"; }
  void setup(const Problem& problem) override;
  QpSolveResult solve(const Linearization& linearization, const Trajectory& linearization_point) override;
  const HpipmSettings& settings() const { return settings_; }

 private:
  struct Impl;
  HpipmSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace turboadmm
