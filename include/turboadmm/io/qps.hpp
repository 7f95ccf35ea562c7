#pragma once
// QPS export (the Maros–Mészáros extension of free MPS read by CPLEX, Gurobi,
// MOSEK, HiGHS): anyone can re-solve our QPs with any solver.
//
// Conventions written (and read back by the tests' reader, tests/support/qps_reader.hpp): sections NAME, ROWS, COLUMNS, RHS, RANGES, BOUNDS,
// QUADOBJ, ENDATA; objective ½ zᵀ P z + qᵀ z + constant with the constant stored as
// minus the RHS of the objective row; QUADOBJ lists the lower triangle of P; every
// variable gets an explicit bound entry (MPS defaults to [0, +inf)).

#include <iosfwd>
#include <string>

#include "turboadmm/backends/centralized/centralized_qp.hpp"

namespace turboadmm {

void write_qps(const SparseQP& qp, std::ostream& out, const std::string& name = "TURBOADMM");
void write_qps_file(const SparseQP& qp, const std::string& path,
                    const std::string& name = "TURBOADMM");

}  // namespace turboadmm
