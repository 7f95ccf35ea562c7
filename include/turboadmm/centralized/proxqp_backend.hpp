#pragma once
// ProxQP (ProxSuite, sparse backend, header-only from the libproxsuite wheel) on the
// centralized QP. Equality rows go to ProxQP's A z = b, everything else (pair rows and
// finite variable boxes) to its l ≤ C z ≤ u.

#include <memory>

#include "turboadmm/qp_backend.hpp"

namespace turboadmm {

struct ProxqpSettings {
  double eps_abs = 1e-9;
  double eps_rel = 0.0;
  long max_iterations = 1000;  // ProxQP converges in tens of iterations here; it has no early infeasibility exit
  bool warm_start = true;  // start each SQP iteration from the previous result
  void validate() const;   // throws InvalidInputError
};

class ProxqpBackend final : public QpBackend {
 public:
  explicit ProxqpBackend(ProxqpSettings settings = {});
  ~ProxqpBackend() override;
  std::string name() const override { return "proxqp"; }
  void setup(const Problem& problem) override;
  QpSolveResult solve(const Linearization& linearization,
                      const Trajectory& linearization_point) override;
  const ProxqpSettings& settings() const { return settings_; }

 private:
  struct Impl;
  ProxqpSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace turboadmm
