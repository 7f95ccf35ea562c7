#pragma once
// OSQP 1.x (C API, the library shipped in the casadi wheel) on the centralized QP.
// Variable boxes become identity rows of A (OSQP has no separate bounds).

#include <memory>

#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {

struct OsqpSettings {
  // Tight tolerances with polishing: the SQP loop checks collision freedom to 1e-6 and
  // dynamics to 1e-8, which a default-accuracy (1e-3) OSQP answer would not meet.
  double eps_abs = 1e-6;
  double eps_rel = 1e-6;
  double rho = 0.1;
  bool adaptive_rho = true;
  bool polish = true;
  int polish_refine_iterations = 10;
  long max_iterations = 100000;
  double time_limit_s = 0.0;   // 0: none
  bool warm_start = true;      // reuse the previous SQP iteration's primal/dual
  // Check termination every this many iterations (OSQP's default 25); a smaller interval
  // stops sooner at the price of computing residuals more often.
  int check_termination = 25;
  // Pair rows ask for d_safe + margin (m): with a loose eps the returned positions then
  // still keep d_safe, as the ADMM backend's margin does (see CentralizedQpBuilder).
  double collision_margin = 0.0;
  void validate() const;       // throws InvalidInputError
};

class OsqpBackend final : public QpBackend {
 public:
  explicit OsqpBackend(OsqpSettings settings = {});
  ~OsqpBackend() override;
  std::string name() const override { return "osqp"; }
  void setup(const Problem& problem) override;
  QpSolveResult solve(const Linearization& linearization,
                      const Trajectory& linearization_point) override;
  const OsqpSettings& settings() const { return settings_; }

 private:
  struct Impl;
  OsqpSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace turboadmm
