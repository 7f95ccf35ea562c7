#pragma once
// qpOASES 3.2 (SQProblem, dense) on the whole centralized QP, "where it fits": its dense
// active-set factorizations grow with the cube of the variable count, so setup() refuses
// problems above max_variables. The SQP's new pair and obstacle rows (and the obstacle rows'
// new lower bounds) go to SQProblem::hotstart, which keeps the previous working set.

#include <memory>

#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {

struct QpoasesSettings {
  int max_variables = 1000;         // setup() throws InvalidInputError above (crossing-8 has 960;
                                    // elastic rows add one slack per pair row on top)
  int max_working_set_changes = 0;  // nWSR per solve; 0: 5 × (variables + rows)
  void validate() const;            // throws InvalidInputError
};

class QpoasesBackend final : public QpBackend {
 public:
  explicit QpoasesBackend(QpoasesSettings settings = {});
  ~QpoasesBackend() override;
  std::string name() const override { return "qpoases"; }
  void setup(const Problem& problem) override;
  QpSolveResult solve(const Linearization& linearization, const Trajectory& linearization_point) override;
  const QpoasesSettings& settings() const { return settings_; }

 private:
  struct Impl;
  QpoasesSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace turboadmm
