#pragma once
// Shared plumbing of the centralized backends: box rows, multiplier bookkeeping, and
// turning a centralized solution into a QpSolveResult. Internal header.

#include <vector>

#include "turboadmm/backends/centralized/centralized_qp.hpp"
#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm::detail {

// [A; S] with S selecting every variable that has a finite bound: for solvers without
// separate variable bounds. Infinite entries of lower/upper are clamped to ±infinity.
struct StackedConstraints {
  SparseMatrix A;
  Vector lower, upper;
  std::vector<int> bounded_variables;  // row num_general_rows + k bounds variable bounded_variables[k]
  int num_general_rows = 0;
};

StackedConstraints stack_variable_bounds(const SparseQP& qp, double infinity);

// Splits multipliers of the stacked rows into row duals and bound duals (kkt.hpp convention).
void split_multipliers(const StackedConstraints& stacked, const Vector& y, int num_variables,
                       Vector& row_duals, Vector& bound_duals);

// The given rows of M, in that order.
SparseMatrix select_rows(const SparseMatrix& M, const std::vector<int>& rows);

// Fills trajectory, primal and duals of `result` from a centralized solution.
void fill_solution(const CentralizedQpBuilder& builder, const Vector& z, const Vector& row_duals,
                   const Vector& bound_duals, QpSolveResult& result);

}  // namespace turboadmm::detail
