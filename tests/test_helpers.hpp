#pragma once
// Small builders shared by the tests.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "turboadmm/turboadmm.hpp"

namespace turboadmm::test {

// The exact discretization of the 2-D double integrator, x = (px, py, vx, vy), u = (ax, ay):
// A, B and the position selector C. Costs, boxes, x0 and the reference are the caller's.
inline AgentModel double_integrator_2d(double dt) {
  AgentModel a;
  a.A = Matrix::Identity(4, 4);
  a.A(0, 2) = a.A(1, 3) = dt;
  a.B = Matrix::Zero(4, 2);
  a.B(0, 0) = a.B(1, 1) = 0.5 * dt * dt;
  a.B(2, 0) = a.B(3, 1) = dt;
  a.C = Matrix::Identity(2, 4);
  return a;
}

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

// A solve stopped early (time limit, observer) is honest: status `status`, the message names the
// stop (`stop_words`) and either the best iterate that passes the problem's checks — which it
// does, recomputed here — or that none passed.
inline void expect_honest_early_stop(const Problem& p, const SqpResult& r, const SqpSettings& s, Status status,
                                     const std::string& stop_words) {
  ASSERT_EQ(r.status, status) << r.message;
  ASSERT_NE(r.message.find(stop_words), std::string::npos) << r.message;
  const bool best = r.message.find("the best iterate that passes") != std::string::npos;
  const bool none = r.message.find("no iterate passed") != std::string::npos;
  ASSERT_TRUE(best != none) << r.message;
  if (best) {
    EXPECT_GE(min_separation(p, r.trajectory).clearance(), -s.collision_tolerance);
    EXPECT_LE(bound_violation(p, r.trajectory), s.bound_tolerance);
    EXPECT_LE(dynamics_residual(p, r.trajectory), 1e-6);
  }
}

}  // namespace turboadmm::test
