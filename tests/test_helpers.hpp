#pragma once
// Small builders shared by the tests.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "turboadmm/turboadmm.hpp"

namespace turboadmm::test {

// Expects `fn` to throw InvalidInputError whose field is `field` and whose message contains `text`.
template <class Fn>
void expect_invalid(Fn&& fn, const std::string& field, const std::string& text) {
  try {
    fn();
    ADD_FAILURE() << "expected InvalidInputError on " << field;
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

// The SQP's first QP: the reference, with the pairs that collide there tie-broken
// (SqpSettings::first_linearization, as SqpSolver does).
inline Linearization first_linearization(const Problem& p) {
  return linearize_pairs(p, reference_trajectory(p), SqpSettings{}.first_linearization(p));
}

// A centralized solution `r` of `qp` satisfies the QP's KKT conditions (kkt.hpp) and reports
// the QP's objective.
inline void expect_kkt(const SparseQP& qp, const QpSolveResult& r) {
  const KktResiduals kkt = kkt_residuals(qp, r.primal, r.row_duals, r.bound_duals);
  EXPECT_LE(kkt.primal, 1e-6);
  EXPECT_LE(kkt.dual, 1e-5);
  EXPECT_LE(kkt.complementarity, 1e-5);
  EXPECT_LE(kkt.sign, 1e-8);
  EXPECT_NEAR(r.info.objective, qp.objective(r.primal), 1e-9 * std::abs(r.info.objective));
}

}  // namespace turboadmm::test
