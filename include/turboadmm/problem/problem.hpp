#pragma once
// The multi-agent problem users bring (docs/design.md §1).
//
//   minimize   Σ_i Σ_t ½‖x_i,t − r_i,t‖²_Q + ½‖u_i,t‖²_R  +  ½‖x_i,T − r_i,T‖²_Q_T
//   subject to x_i,t+1 = A x_i,t + B u_i,t,  x_i,0 = x0,  boxes on x_i,1..T and u_i,0..T−1,
//              ‖C_i x_i,t − C_j x_j,t‖ ≥ d_ij for every listed pair, t = 1..T,
//              dist(C_i x_i,t, O) ≥ r_i for every obstacle O, t = 1..T (problem/obstacle.hpp),
//
// with the pair distance d_ij = r_i + r_j from the agents' radii (an agent without a radius
// has d_safe / 2: without radii every pair keeps d_safe). Positions at t = 0 are fixed by x0;
// validation rejects starts closer than their pair distance.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "turboadmm/problem/obstacle.hpp"

namespace turboadmm {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

// One agent: its own dynamics, weights, boxes, start and reference.
// Heterogeneous agents (different n, m) are allowed; the position dimension
// (rows of C) must be the same for all agents.
struct AgentModel {
  std::string name;
  Matrix A;          // n × n
  Matrix B;          // n × m
  Matrix C;          // d_p × n, position selector
  Matrix Q;          // n × n, stage state weight (symmetric PSD)
  Matrix R;          // m × m, input weight (symmetric positive definite)
  Matrix Q_T;        // n × n, terminal state weight (symmetric PSD)
  Vector x_min;      // n, lower state box on x_1..x_T (-inf allowed)
  Vector x_max;      // n, upper state box
  Vector u_min;      // m, lower input box on u_0..u_{T-1}
  Vector u_max;      // m
  Vector x0;         // n, initial state
  Matrix reference;  // n × (T+1), column t is r_t
  // m, the agent's size: a pair keeps r_i + r_j. Unset: d_safe / 2 (Problem::radius).
  std::optional<double> radius;

  int state_dim() const { return static_cast<int>(A.rows()); }
  int input_dim() const { return static_cast<int>(B.cols()); }
  int position_dim() const { return static_cast<int>(C.rows()); }
};

struct AgentPair {
  int i = 0;  // i < j
  int j = 0;
  friend bool operator==(const AgentPair& a, const AgentPair& b) { return a.i == b.i && a.j == b.j; }
};

struct Problem {
  std::vector<AgentModel> agents;
  int horizon = 0;      // T
  double d_safe = 0.0;  // separation of a pair whose agents have no radius (2 × the default radius)
  std::vector<AgentPair> pairs;  // collision pairs, each i < j, no duplicates
  std::vector<Obstacle> obstacles;  // static, kept out of by every agent (its radius away)

  int num_agents() const { return static_cast<int>(agents.size()); }
  int position_dim() const { return agents.empty() ? 0 : agents.front().position_dim(); }
  double radius(int i) const { return agents[static_cast<std::size_t>(i)].radius.value_or(0.5 * d_safe); }
  // The distance the pair (i, j) keeps: r_i + r_j.
  double pair_distance(int i, int j) const { return radius(i) + radius(j); }
  double pair_distance(const AgentPair& pair) const { return pair_distance(pair.i, pair.j); }
  bool has_radii() const;  // some agent has a radius (else every pair keeps d_safe)
  // The largest pair distance over the listed pairs (d_safe when there are none).
  double max_pair_distance() const;
};

// Size limits, checked before anything is allocated for them: far beyond what the solvers
// handle on one machine (all pairs of 10,000 agents are 5e7 pairs, 400 MB as a list; the
// solve's own memory check, SqpSettings::memory_limit_bytes, refuses such sizes anyway),
// small enough that the list of all pairs and eigen-decompositions at validation stay cheap.
constexpr int kMaxAgents = 10000;
constexpr int kMaxStateDim = 1000;  // n and m per agent

// Every pair (i, j) with 0 ≤ i < j < num_agents, in lexicographic order.
// Throws InvalidInputError("num_agents") above kMaxAgents.
std::vector<AgentPair> all_pairs(int num_agents);

struct ValidationOptions {
  double symmetry_tolerance = 1e-9;  // relative, on ‖M − Mᵀ‖∞ / max(1, ‖M‖∞)
  double psd_tolerance = 1e-10;      // relative, smallest eigenvalue ≥ −tol·max(1, ‖M‖)
  double pd_tolerance = 1e-12;       // R needs smallest eigenvalue > tol·max(1, ‖R‖)
};

// Throws InvalidInputError naming the agent and field (e.g. "agents[2].R") on:
// empty problem, more than kMaxAgents agents, n or m above kMaxStateDim,
// T < 1, d_safe ≤ 0 or not finite, a radius < 0 or not finite, a pair distance ≤ 0,
// dimension mismatches, NaN/Inf in
// any matrix or in x0 (bounds may be ±inf, never NaN), non-symmetric or non-PSD Q / Q_T,
// R not positive definite, lower bound > upper bound,
// bad pair indices or duplicates, initial positions of a pair closer than its distance,
// obstacles of the wrong dimension, non-finite, empty or unbounded (a polytope with more than
// kMaxPolytopeFaces faces, or in more than 3 dimensions), and starts closer to an obstacle
// than the agent's radius.
void validate(const Problem& problem, const ValidationOptions& options = {});

}  // namespace turboadmm
