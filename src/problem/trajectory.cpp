#include "turboadmm/problem/trajectory.hpp"

#include "problem/near_pairs.hpp"
#include "problem/separation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>


namespace turboadmm {

Trajectory reference_trajectory(const Problem& problem) {
  Trajectory traj;
  for (const auto& agent : problem.agents) {
    Matrix states = agent.reference;
    states.col(0) = agent.x0;
    traj.states.push_back(std::move(states));
    traj.inputs.push_back(Matrix::Zero(agent.input_dim(), problem.horizon));
  }
  return traj;
}

Trajectory rollout(const Problem& problem, const std::vector<Matrix>& inputs) {
  Trajectory traj;
  traj.inputs = inputs;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    Matrix x(a.state_dim(), problem.horizon + 1);
    x.col(0) = a.x0;
    for (int t = 0; t < problem.horizon; ++t) x.col(t + 1) = a.A * x.col(t) + a.B * inputs[i].col(t);
    traj.states.push_back(std::move(x));
  }
  return traj;
}

// These run at every period end of the ADMM loop (and every SQP iteration) on every agent and
// pair: plain loops over the columns of the few-row matrices, no temporaries, the usual state
// and input sizes fixed at compile time (fully unrolled loops). Eigen's dynamic-size products
// of a 4 × 4 matrix with a 4 × T block cost ~14 instructions per flop.
namespace {

// f(std::integral_constant<int, K>) with K = rows for the usual sizes, K = 0 (runtime) else.
template <class F>
void with_rows(int rows, F&& f) {
  switch (rows) {
    case 2: return f(std::integral_constant<int, 2>{});
    case 3: return f(std::integral_constant<int, 3>{});
    case 4: return f(std::integral_constant<int, 4>{});
    case 6: return f(std::integral_constant<int, 6>{});
    default: return f(std::integral_constant<int, 0>{});
  }
}

// Σ_t (x_t − r_t)ᵀ W (x_t − r_t) over columns [first, last) of column-major rows × · arrays
// (without a reference r: Σ_t x_tᵀ W x_t), as Σ_c d_c (Σ_k W_kc d_k) per column. K: rows at
// compile time, 0: runtime.
template <int K, bool kReference>
double quadratic_sum(const Matrix& W, const double* x, const double* r, int rows_runtime, int first, int last) {
  const int rows = K > 0 ? K : rows_runtime;
  double f = 0.0;
  const double* w = W.data();
  for (int t = first; t < last; ++t) {
    const Eigen::Index o = static_cast<Eigen::Index>(rows) * t;
    const auto d = [&](int k) { return kReference ? x[o + k] - r[o + k] : x[o + k]; };
    for (int c = 0; c < rows; ++c) {
      const double* wc = w + static_cast<Eigen::Index>(rows) * c;
      double column = 0.0;
      for (int k = 0; k < rows; ++k) column += wc[k] * d(k);
      f += d(c) * column;
    }
  }
  return f;
}

// max over t of ‖x_t+1 − A x_t − B u_t‖∞ for one agent; N, M: sizes at compile time (0: runtime).
template <int N, int M>
double agent_dynamics_residual(const AgentModel& a, int T, const double* x, const double* u) {
  const int n = N > 0 ? N : a.state_dim(), m = M > 0 ? M : a.input_dim();
  const double *A = a.A.data(), *B = a.B.data();
  double r = 0.0;
  for (int t = 0; t < T; ++t) {
    const double *xt = x + static_cast<Eigen::Index>(n) * t, *ut = u + static_cast<Eigen::Index>(m) * t;
    for (int k = 0; k < n; ++k) {  // row k of x_t+1 − A x_t − B u_t
      double next = 0.0;
      for (int c = 0; c < n; ++c) next += A[static_cast<Eigen::Index>(n) * c + k] * xt[c];
      for (int c = 0; c < m; ++c) next += B[static_cast<Eigen::Index>(n) * c + k] * ut[c];
      r = std::max(r, std::abs(xt[n + k] - next));
    }
  }
  return r;
}

// max over k and columns [first, cols) of the box excess max(lo_k − v, v − hi_k, 0); K: rows
// at compile time (0: runtime).
template <int K>
double box_excess(const Matrix& values, const Vector& lo, const Vector& hi, int first_col) {
  const Eigen::Index rows = K > 0 ? K : values.rows();
  const double *x = values.data(), *l = lo.data(), *h = hi.data();
  double v = 0.0;
  for (Eigen::Index t = first_col; t < values.cols(); ++t)
    for (Eigen::Index k = 0; k < rows; ++k) {
      const double value = x[t * rows + k];
      v = std::max(v, std::max(l[k] - value, value - h[k]));
    }
  return v;
}

double box_excess(const Matrix& values, const Vector& lo, const Vector& hi, int first_col) {
  double v = 0.0;
  with_rows(static_cast<int>(values.rows()),
            [&](auto tag) { v = box_excess<decltype(tag)::value>(values, lo, hi, first_col); });
  return v;
}

// The closest (pair, step) over steps 0..steps − 1 of two agents' positions (dp × steps,
// column-major): updates best2 (squared distance) and best. DP: rows at compile time (0: runtime).
template <int DP>
void closest_step(const double* p, const double* q, int dp_runtime, int steps, double& best2, int& best_step) {
  const int dp = DP > 0 ? DP : dp_runtime;
  for (int t = 0; t < steps; ++t) {
    double d2 = 0.0;
    for (int k = 0; k < dp; ++k) {
      const double g = p[dp * t + k] - q[dp * t + k];
      d2 += g * g;
    }
    if (d2 < best2) best2 = d2, best_step = t;
  }
}

}  // namespace

double objective(const Problem& problem, const Trajectory& traj) {
  double f = 0.0;
  const int T = problem.horizon;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    const int n = a.state_dim(), m = a.input_dim();
    const double *x = traj.states[i].data(), *r = a.reference.data(), *u = traj.inputs[i].data();
    with_rows(n, [&](auto tag) {
      constexpr int K = decltype(tag)::value;
      f += 0.5 * quadratic_sum<K, true>(a.Q, x, r, n, 0, T);
      f += 0.5 * quadratic_sum<K, true>(a.Q_T, x, r, n, T, T + 1);
    });
    with_rows(m, [&](auto tag) { f += 0.5 * quadratic_sum<decltype(tag)::value, false>(a.R, u, nullptr, m, 0, T); });
  }
  return f;
}

double dynamics_residual(const Problem& problem, const Trajectory& traj) {
  double r = 0.0;
  const int T = problem.horizon;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    const double *x = traj.states[i].data(), *u = traj.inputs[i].data();
    for (int k = 0; k < a.state_dim(); ++k) r = std::max(r, std::abs(x[k] - a.x0[k]));
    const int n = a.state_dim(), m = a.input_dim();
    if (n == 4 && m == 2)  // the 2-D double integrator (and below, the 3-D one)
      r = std::max(r, agent_dynamics_residual<4, 2>(a, T, x, u));
    else if (n == 6 && m == 3)
      r = std::max(r, agent_dynamics_residual<6, 3>(a, T, x, u));
    else
      r = std::max(r, agent_dynamics_residual<0, 0>(a, T, x, u));
  }
  return r;
}

double bound_violation(const Problem& problem, const Trajectory& traj) {
  double v = 0.0;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    v = std::max(v, box_excess(traj.states[i], a.x_min, a.x_max, 1));  // x_0 is given, not boxed
    v = std::max(v, box_excess(traj.inputs[i], a.u_min, a.u_max, 0));
  }
  return v;
}

namespace detail {

Separation min_separation(const Problem& problem, const Trajectory& traj, LoopRunner& runner) {
  const int dp = problem.position_dim(), steps = problem.horizon + 1;
  // C x_t, t = 0..T, once per agent, into one array (agent i at i · dp · steps).
  std::vector<double> positions(problem.agents.size() * static_cast<size_t>(dp) * steps);
  for (size_t i = 0; i < problem.agents.size(); ++i) {
    const Matrix& C = problem.agents[i].C;
    with_rows(static_cast<int>(C.cols()), [&](auto tag) {
      constexpr int K = decltype(tag)::value;
      const int n = K > 0 ? K : static_cast<int>(C.cols());
      const double *c = C.data(), *x = traj.states[i].data();
      double* out = positions.data() + i * dp * steps;
      for (int t = 0; t < steps; ++t)
        for (int k = 0; k < dp; ++k) {
          double v = 0.0;
          for (int j = 0; j < n; ++j) v += c[static_cast<Eigen::Index>(dp) * j + k] * x[n * t + j];
          out[dp * t + k] = v;
        }
    });
  }
  if (problem.num_agents() >= kNearPairAgents) {  // the pairs near enough to hold the minimum, by a grid
    std::vector<const double*> columns(problem.agents.size());
    for (size_t i = 0; i < columns.size(); ++i) columns[i] = positions.data() + i * dp * steps;
    LeastClearance least;
    if (least_clearance_near(problem, PairIndex(problem), columns, steps, problem.max_pair_distance(), least)) {
      const AgentPair& pair = problem.pairs[static_cast<size_t>(least.pair)];
      return {least.distance, pair.i, pair.j, least.step, least.required};
    }
  }
  // Per pair its closest step (squared distances, one square root per pair), then the pair
  // with the least clearance (distance − its pair distance). The pairs in shares (O(N² T));
  // each share's least, then the first least in share order: the serial loop's (the first
  // pair and step at the minimum), whatever ran the shares.
  const double inf = std::numeric_limits<double>::infinity();
  Separation best_in[kLoopShares];
  runner.run(static_cast<int>(problem.pairs.size()), [&](int share, int first, int last) {
    Separation best;
    best.distance = inf;
    with_rows(dp, [&](auto tag) {
      for (int e = first; e < last; ++e) {
        const AgentPair& pair = problem.pairs[e];
        double d2 = inf;
        int step = -1;
        closest_step<decltype(tag)::value>(positions.data() + static_cast<size_t>(pair.i) * dp * steps,
                                           positions.data() + static_cast<size_t>(pair.j) * dp * steps, dp, steps,
                                           d2, step);
        const double distance = std::sqrt(d2), required = problem.pair_distance(pair);
        if (distance - required < best.clearance()) best = {distance, pair.i, pair.j, step, required};
      }
    });
    best_in[share] = best;
  });
  Separation best;
  best.distance = inf;
  for (int s = 0; s < loop_shares(static_cast<int>(problem.pairs.size())); ++s)
    if (best_in[s].clearance() < best.clearance()) best = best_in[s];
  return best;
}

}  // namespace detail

Separation min_separation(const Problem& problem, const Trajectory& traj) {
  return detail::min_separation(problem, traj, detail::serial_runner());
}

ObstacleClearance min_obstacle_clearance(const Problem& problem, const Trajectory& traj) {
  ObstacleClearance best;
  best.clearance = std::numeric_limits<double>::infinity();
  if (problem.obstacles.empty()) return best;
  Vector position(problem.position_dim());
  for (int i = 0; i < problem.num_agents(); ++i) {
    const Matrix& C = problem.agents[i].C;
    const double r = problem.radius(i);
    for (int t = 0; t <= problem.horizon; ++t) {
      position.noalias() = C * traj.states[i].col(t);
      for (int k = 0; k < static_cast<int>(problem.obstacles.size()); ++k) {
        const double d = obstacle_distance(problem.obstacles[k], position);
        if (d - r < best.clearance || std::isnan(d)) {
          best = {std::isnan(d) ? -std::numeric_limits<double>::infinity() : d - r, d, r, i, k, t};
          if (std::isnan(d)) return best;
        }
      }
    }
  }
  return best;
}

double mean_terminal_error(const Problem& problem, const Trajectory& traj) {
  double sum = 0.0;
  const int T = problem.horizon;
  for (int i = 0; i < problem.num_agents(); ++i) {
    const auto& a = problem.agents[i];
    sum += (a.C * (traj.states[i].col(T) - a.reference.col(T))).norm();
  }
  return problem.agents.empty() ? 0.0 : sum / problem.num_agents();
}

}  // namespace turboadmm
