// Four agents at the corners of a square swap diagonally, built field by field (no
// built-in scenario), solved by TurboADMM and checked against OSQP.
// Exit code 0 only if both solve collision-free and agree on the objective.
#include <turboadmm/turboadmm.hpp>

#include <cmath>
#include <iostream>
#include <limits>

namespace {

using turboadmm::Matrix;
using turboadmm::Vector;

constexpr int kHorizon = 20;
constexpr double kInf = std::numeric_limits<double>::infinity();

// 2D double integrator (dt = 1 s) at rest at `start`, tracking the straight line to `goal`.
turboadmm::AgentModel make_agent(const std::string& name, Eigen::Vector2d start, Eigen::Vector2d goal) {
  turboadmm::AgentModel a;
  a.name = name;
  a.A = Matrix::Identity(4, 4);
  a.A.topRightCorner(2, 2) = Matrix::Identity(2, 2);
  a.B = Matrix(4, 2);
  a.B << 0.5, 0, 0, 0.5, 1, 0, 0, 1;
  a.C = Matrix::Identity(2, 4);
  a.Q = Vector((Vector(4) << 1, 1, 0.1, 0.1).finished()).asDiagonal();
  a.R = 0.1 * Matrix::Identity(2, 2);
  a.Q_T = 10 * a.Q;
  a.x_min = (Vector(4) << -kInf, -kInf, -2, -2).finished();
  a.x_max = -a.x_min;
  a.u_min = Vector::Constant(2, -1.0);
  a.u_max = Vector::Constant(2, 1.0);
  a.x0 = (Vector(4) << start, 0, 0).finished();
  a.reference = Matrix(4, kHorizon + 1);
  const Eigen::Vector2d velocity = (goal - start) / kHorizon;
  for (int t = 0; t <= kHorizon; ++t) a.reference.col(t) << start + t * velocity, velocity;
  return a;
}

}  // namespace

int main() {
  turboadmm::Problem problem;
  problem.horizon = kHorizon;
  problem.d_safe = 2.0;
  const Eigen::Vector2d corners[] = {{6, 6.2}, {-6.1, 6}, {-6, -6.2}, {6.1, -6}};
  for (int k = 0; k < 4; ++k) problem.agents.push_back(make_agent("agent" + std::to_string(k), corners[k], -corners[k]));
  problem.pairs = turboadmm::all_pairs(4);

  turboadmm::AdmmSettings admm;
  admm.threads = 1;  // OpenMP threads over agents and pairs
  turboadmm::SqpSolver solver(std::make_unique<turboadmm::AdmmBackend>(admm));
  solver.setup(problem);  // throws InvalidInputError naming the field
  const turboadmm::SqpResult turbo = solver.solve();
  const turboadmm::SqpResult osqp = turboadmm::solve(problem, "osqp");
  std::cout << turboadmm::result_summary(problem, turbo);

  const double gap = std::abs(turbo.objective - osqp.objective) / std::abs(osqp.objective);
  std::cout << "osqp objective " << osqp.objective << ", relative gap " << gap << '\n';
  const bool ok = turboadmm::is_solved(turbo.status) && turboadmm::is_solved(osqp.status) &&
                  turbo.min_separation.distance >= problem.d_safe - 1e-6 && gap < 1e-3;
  return ok ? 0 : 1;
}
