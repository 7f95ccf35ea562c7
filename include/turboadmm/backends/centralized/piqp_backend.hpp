#pragma once
// PIQP (proximal interior point, sparse, header-only from the casadi wheel) on the centralized
// QP: the open interior-point solver standing in for MOSEK, which needs a licence. Dynamics
// rows go to PIQP's A z = b, pair and obstacle rows to h_l ≤ G z ≤ h_u, boxes to its native
// x_l ≤ z ≤ x_u.

#include <memory>

#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {

struct PiqpSettings {
  double eps_abs = 1e-8;  // PIQP's defaults: primal/dual residuals and duality gap
  double eps_rel = 1e-9;
  long max_iterations = 250;
  void validate() const;  // throws InvalidInputError
};

class PiqpBackend final : public QpBackend {
 public:
  explicit PiqpBackend(PiqpSettings settings = {});
  ~PiqpBackend() override;
  std::string name() const override { return "piqp"; }
  void setup(const Problem& problem) override;
  QpSolveResult solve(const Linearization& linearization, const Trajectory& linearization_point) override;
  const PiqpSettings& settings() const { return settings_; }

 private:
  struct Impl;
  PiqpSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace turboadmm
