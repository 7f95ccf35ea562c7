#pragma once
// The pair side of the consensus ADMM (docs/design.md §4). Every pair e = (i, j) keeps, at every
// step t = 1..T, a copy w_e,t = (a, b) of the two positions (C_i x_i,t, C_j x_j,t) and their
// scaled duals (y_a, y_b). The copy must lie in the pair set
//   half-space (inside SQP):  n_e,tᵀ (a − b) ≥ d       or   exact:  ‖a − b‖ ≥ d.

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "turboadmm/backends/admm/step_run.hpp"
#include "turboadmm/problem/problem.hpp"

namespace turboadmm {

// Elastic pair sets (Linearization::elastic_weight μ): the pair step minimizes
//   (ρ/2)(‖a − v_a‖² + ‖b − v_b‖²) + μ·max(0, d − nᵀ(a − b)),
// whose solution is the projection's move clipped: each copy moves by
// τ = min(shortfall/2, μ/ρ) along ±n. `max_move` is μ/ρ (+inf: the hard projection).
// The exact mode clips its move along the difference direction the same way.
constexpr double kHardPairSet = std::numeric_limits<double>::infinity();

enum class PairProjection { HalfSpace, Exact };
const char* to_string(PairProjection projection);  // "half-space" / "exact"

// Euclidean projection of (a, b) onto {n ᵀ(a − b) ≥ d}, n a unit vector: keep the midpoint and
// move a and b apart along ±n by half the shortfall. In place.
void project_half_space(const Eigen::Ref<const Vector>& n, double d, Eigen::Ref<Vector> a, Eigen::Ref<Vector> b,
                        double max_move = kHardPairSet);

// Projection of (a, b) onto the non-convex {‖a − b‖ ≥ d}: keep the midpoint, push a and b apart
// along their difference (along n when they coincide). In place.
void project_exact(const Eigen::Ref<const Vector>& n, double d, Eigen::Ref<Vector> a, Eigen::Ref<Vector> b,
                   double max_move = kHardPairSet);

// Sub-sample rows (SqpSettings::between_samples, docs/design.md §8.3): the copy at step t keeps,
// instead of its own sample row, the rows of the intervals before and after it,
// n_(t−1,t)ᵀ(a − b) ≥ d and n_(t,t+1)ᵀ(a − b) ≥ d: both ends of an interval's chord in one
// half-space keep the whole chord d away. `normals` column k is interval (k, k+1), k = 0..T−1
// (the last copy has the interval before it only); `distance` includes the curvature margin.
struct IntervalRows {
  const Matrix* normals = nullptr;  // d_p × T; nullptr: the sample rows
  double distance = 0.0;
  bool on() const { return normals != nullptr; }
};

// The (clipped) projection of (a, b) onto {n1ᵀ(a − b) ≥ d} ∩ {n2ᵀ(a − b) ≥ d} (n2 may be nullptr:
// n1's alone), keeping the midpoint: the exact minimizer of (ρ/2)‖(a, b) − (a0, b0)‖² +
// μ Σ_k max(0, d − n_kᵀ(a − b)) with max_move = μ/ρ (+inf: the hard projection). In place;
// returns the largest shortfall left. dp ≤ 3.
double project_two_half_spaces(int dp, const double* n1, const double* n2, double d, double max_move, double* a,
                               double* b);

// One pair's consensus state; d_p × T matrices, column t−1 for step t.
struct PairConsensus {
  Matrix a, b;            // copies of the positions of agents i and j
  Matrix ya, yb;          // scaled duals of C_i x_i = a and C_j x_j = b
  // Inf-norm pieces of the residuals of the last update, reduced over pairs by the solver.
  double primal = 0.0;    // max |C x − w|
  double change = 0.0;    // max |w − w_prev| (ρ times it is the dual residual)
  double position = 0.0;  // max(|C x|, |w|)   (only when update() is asked for `relative`)
  double dual = 0.0;      // max |y|           (likewise)
  double shortfall = 0.0; // max over steps of d − nᵀ(a − b) at the new copies (> 0: elastic slack)

  void resize(int position_dim, int horizon);
  // w = Proj(C x + y) with y = 0: the start of a fresh solve.
  void reset(const Matrix& normals, const Matrix& pos_i, const Matrix& pos_j, double d, PairProjection mode,
             double max_move = kHardPairSet, const IntervalRows& intervals = {});
  // Where a step writes the stepped copies' state before and after it (either may be nullptr):
  // acceleration reads them. Per maximal run of consecutive stepped steps, in step order, four
  // blocks of d_p·(run length) entries: a, b, y_a, y_b, each as stored (column-major d_p × run).
  struct StepRecord {
    double* before = nullptr;
    double* after = nullptr;
  };
  // One ADMM pair step: x̂ = α C x + (1 − α) w, w ← Proj(x̂ + y), y ← y + x̂ − w; fills the
  // residual pieces (position and dual only if `relative`: they scale eps_rel). `runs`, if
  // given, are the steps in the consensus (in step order, disjoint, not adjacent: maximal
  // runs); the others are left untouched. nullptr: every step.
  void update(const Matrix& normals, const Matrix& pos_i, const Matrix& pos_j, double d, double alpha,
              PairProjection mode, bool relative = true, double max_move = kHardPairSet,
              const std::vector<StepRun>* runs = nullptr, const StepRecord* record = nullptr,
              const IntervalRows& intervals = {});
};

}  // namespace turboadmm
