#pragma once
// Convexification of the collision constraints around a trajectory (docs/design.md §2):
//   n_e,t = (p̄_i,t − p̄_j,t) / ‖p̄_i,t − p̄_j,t‖,   n_e,tᵀ (p_i,t − p_j,t) ≥ d_e
// (d_e = r_i + r_j, Problem::pair_distance), and of the obstacle constraints (§2.5):
//   n_i,o,t = obstacle_proximity(O, p̄_i,t).normal,   n_i,o,tᵀ p_i,t ≥ h_O(n) + r_i
// (h_O(n) ≥ max over O of nᵀx: every point of the half-space is r_i from O).

#include <limits>
#include <vector>

#include "turboadmm/problem/trajectory.hpp"

namespace turboadmm {

// One agent's obstacle rows: row k keeps normals.col(k)ᵀ C x_t ≥ offsets[k] at t = step[k],
// for obstacle obstacle[k]. Which rows an agent has (the plan) follows from the problem alone
// (plan_obstacle_rows); a linearization sets their normals and offsets.
struct ObstacleRows {
  std::vector<int> obstacle, step;  // per row: obstacle index, step t = 1..T
  Matrix normals;                   // d_p × rows, unit
  Vector offsets;                   // per row: the obstacle's extent along the normal + r_i
  int size() const { return static_cast<int>(step.size()); }
};

struct Linearization {
  // normals[e] is d_p × T; column t−1 is the unit normal of pair e at step t = 1..T.
  std::vector<Matrix> normals;
  // How many (pair, step) normals came from the tie-break rule below.
  int tie_breaks = 0;
  // Elastic pair rows (docs/design.md §2.2): n_e,tᵀ(p_i,t − p_j,t) ≥ d_safe − s_e,t, s_e,t ≥ 0,
  // with the exact L1 penalty elastic_weight·Σ s_e,t added to the objective. Every such QP is
  // feasible whatever the normals; when the hard QP is feasible and elastic_weight exceeds its
  // largest pair multiplier, both have the same solution (slacks zero). +inf: hard rows.
  double elastic_weight = std::numeric_limits<double>::infinity();
  bool is_elastic() const { return elastic_weight < std::numeric_limits<double>::infinity(); }
  // Sub-sample rows (SqpSettings::between_samples; add_interval_rows): interval_normals[e] is
  // d_p × T, column k the normal of interval (k, k+1), k = 0..T−1. The copies at both ends of
  // an interval keep n ᵀ(p_i − p_j) ≥ d_safe + interval_margin: the chord between them then
  // keeps that distance, and the motion between the samples d_safe (interval_margin bounds how
  // far it leaves the chord). They replace the sample rows (an end of a safe chord is safe).
  // Empty: the sample rows only.
  std::vector<Matrix> interval_normals;
  double interval_margin = 0.0;
  bool has_intervals() const { return !interval_normals.empty(); }
  // Per agent, its obstacle rows (empty when the problem has no obstacles).
  std::vector<ObstacleRows> obstacle_rows;
  bool has_obstacles() const { return !obstacle_rows.empty(); }
};

struct LinearizationOptions {
  // Pairs closer than this (m) at a step use the tie-break normal instead of their gap
  // direction. 1e-9 handles exact coincidence.
  double tie_break_distance = 1e-9;
  // And pairs closer than tie_break_fraction·(d_e − tie_break_tolerance), d_e their pair
  // distance: the SQP loop's first linearization tie-breaks every pair that collides at the
  // reference (SqpSettings::reference_tie_break).
  double tie_break_fraction = 0.0;
  double tie_break_tolerance = 0.0;
  // The threshold of a pair with distance d_e: the larger of the two above.
  double tie_break_threshold(double pair_distance) const {
    const double relative = tie_break_fraction * (pair_distance - tie_break_tolerance);
    return relative > tie_break_distance ? relative : tie_break_distance;
  }
};

// Normals of every pair of `problem.pairs` at every step, taken from `around`, and the
// obstacle rows (plan_obstacle_rows, linearize_obstacles) when the problem has obstacles.
//
// Tie-break for coincident (closer than tie_break_threshold) positions, deterministic and
// in this order:
//  1. perpendicular to the pair's relative reference velocity C(r_i,t+1 − r_i,t) −
//     C(r_j,t+1 − r_j,t) (t < T; the backward difference at t = T), in the first two
//     position coordinates, so agents pass each other side by side; on the side of the
//     references' own offset at their closest approach (rotated +90° when they meet exactly):
//     references that pass slightly apart keep their order, the cheap local optimum;
//  2. if that velocity vanishes, the direction between the two initial positions
//     (never zero: validation keeps starts their pair distance apart);
//  3. failing both (only for a caller-built trajectory), the first coordinate axis.
Linearization linearize_pairs(const Problem& problem, const Trajectory& around,
                              const LinearizationOptions& options = {});

// The rows every solver of `problem` keeps: agent i gets (obstacle o, step t) unless its
// reachable positions at t (problem/reachability.hpp) are provably farther than r_i from o's
// bounding box (then no feasible trajectory can violate the constraint there). Normals unset
// (zero). Empty without obstacles. Expects a validated problem.
std::vector<ObstacleRows> plan_obstacle_rows(const Problem& problem);

// Sets every planned row's normal and offset from the agents' positions at `around`
// (obstacle_proximity: the closest point's direction outside), and, inside an obstacle, the side
// on which the agent's path passes its centre (offset obstacle_support + r_i). With
// options.tie_break_fraction > 0 (the SQP loop's first linearization, at the reference) the
// passing side also takes every point closer than tie_break_fraction·(r_i − tie_break_tolerance):
// a reference that grazes an obstacle's entry side at one step, is inside at the next and 0.5 m
// past its exit side at the one after gets entry and exit half-spaces 2 r_i + the depth apart,
// more than its velocity box lets it cross (crossing-4 with a 1.2 m box: every centralized
// backend's first QP infeasible, tests/test_obstacles_centralized.cpp).
void linearize_obstacles(const Problem& problem, const Trajectory& around, std::vector<ObstacleRows>& rows,
                         const LinearizationOptions& options = {});

// The tie-break normal above, of pair `pair` at step t = 1..T.
Vector tie_break_normal(const Problem& problem, const AgentPair& pair, int t);

// The point of the chord from r_from to r_to (relative positions p_i − p_j at two consecutive
// samples) closest to the origin (the other agent).
Vector closest_chord_point(const Eigen::Ref<const Vector>& r_from, const Eigen::Ref<const Vector>& r_to);

// Adds the sub-sample rows to `lin`: each interval's normal is the direction of its chord's
// closest point at `around` (the chord's supporting half-space), the tie-break normal of the
// interval's end where that point is within options.tie_break_threshold of the origin; the
// interval margin is between_sample_margin(problem).
void add_interval_rows(const Problem& problem, const Trajectory& around, Linearization& lin,
                       const LinearizationOptions& options = {});

// How far the motion between two samples can leave their chord, over the pairs:
// dt²(‖u_i‖max + ‖u_j‖max)/8 (a double integrator's position under a held input u is the
// chord's plus τ(τ − dt)u/2). Throws InvalidInputError unless every agent is a double
// integrator (problem/between_samples.hpp) with finite input boxes: for others the motion
// between the samples is not known exactly.
double between_sample_margin(const Problem& problem);

}  // namespace turboadmm
