#include "backends/centralized/centralized_backend.hpp"

#include <algorithm>
#include <cmath>

namespace turboadmm::detail {

StackedConstraints stack_variable_bounds(const SparseQP& qp, double infinity) {
  StackedConstraints s;
  s.num_general_rows = qp.num_rows();
  for (int k = 0; k < qp.num_variables(); ++k)
    if (std::isfinite(qp.var_lower(k)) || std::isfinite(qp.var_upper(k))) s.bounded_variables.push_back(k);
  const int rows = s.num_general_rows + static_cast<int>(s.bounded_variables.size());

  std::vector<Eigen::Triplet<double, int>> entries;
  entries.reserve(qp.A.nonZeros() + s.bounded_variables.size());
  for (int c = 0; c < qp.A.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(qp.A, c); it; ++it) entries.emplace_back(it.row(), c, it.value());
  s.lower.resize(rows);
  s.upper.resize(rows);
  s.lower.head(s.num_general_rows) = qp.row_lower;
  s.upper.head(s.num_general_rows) = qp.row_upper;
  for (std::size_t k = 0; k < s.bounded_variables.size(); ++k) {
    const int row = s.num_general_rows + static_cast<int>(k), var = s.bounded_variables[k];
    entries.emplace_back(row, var, 1.0);
    s.lower(row) = qp.var_lower(var);
    s.upper(row) = qp.var_upper(var);
  }
  s.A.resize(rows, qp.num_variables());
  s.A.setFromTriplets(entries.begin(), entries.end());
  s.A.makeCompressed();
  s.lower = s.lower.cwiseMax(-infinity);
  s.upper = s.upper.cwiseMin(infinity);
  return s;
}

void split_multipliers(const StackedConstraints& s, const Vector& y, int num_variables, Vector& row_duals,
                       Vector& bound_duals) {
  row_duals = y.head(s.num_general_rows);
  bound_duals = Vector::Zero(num_variables);
  for (std::size_t k = 0; k < s.bounded_variables.size(); ++k)
    bound_duals(s.bounded_variables[k]) = y(s.num_general_rows + static_cast<int>(k));
}

SparseMatrix select_rows(const SparseMatrix& M, const std::vector<int>& rows) {
  std::vector<int> new_index(M.rows(), -1);
  for (std::size_t k = 0; k < rows.size(); ++k) new_index[rows[k]] = static_cast<int>(k);
  std::vector<Eigen::Triplet<double, int>> entries;
  for (int c = 0; c < M.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(M, c); it; ++it)
      if (new_index[it.row()] >= 0) entries.emplace_back(new_index[it.row()], c, it.value());
  SparseMatrix out(static_cast<int>(rows.size()), M.cols());
  out.setFromTriplets(entries.begin(), entries.end());
  out.makeCompressed();
  return out;
}

void fill_solution(const CentralizedQpBuilder& builder, const Vector& z, const Vector& row_duals,
                   const Vector& bound_duals, QpSolveResult& result) {
  result.primal = z;
  result.row_duals = row_duals;
  result.bound_duals = bound_duals;
  result.trajectory = builder.unpack(z);
  result.info.objective = builder.qp().objective(z);
}

}  // namespace turboadmm::detail
