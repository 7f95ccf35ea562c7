#pragma once
// ProxQP (ProxSuite, sparse backend, header-only from the libproxsuite wheel) on the
// centralized QP. Equality rows go to ProxQP's A z = b, everything else (pair rows and
// finite variable boxes) to its l ≤ C z ≤ u.

#include <memory>

#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {

struct ProxqpSettings {
  double eps_abs = 1e-8;
  double eps_rel = 0.0;
  long max_iterations = 5000;
  // Start each SQP iteration from the previous result. Off by default: with ProxQP 0.7.3's
  // WARM_START_WITH_PREVIOUS_RESULT the second QP of crossing-14 ran > 200 s without
  // converging, while the default equality-constrained guess takes ~40 iterations.
  bool warm_start = false;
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
