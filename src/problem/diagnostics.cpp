// Ill-conditioning warnings (diagnostics.hpp).
#include "turboadmm/problem/diagnostics.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

namespace turboadmm {

namespace {

std::string agent_field(int agent, const char* field) {
  return "agents[" + std::to_string(agent) + "]." + field;
}

std::string sci(double x) {
  std::ostringstream s;
  s.precision(2);
  s << std::scientific << x;
  return s.str();
}

// max |entry| / min nonzero |entry|; 1 for a matrix without nonzeros.
double dynamic_range(const Matrix& m) {
  double largest = 0.0, smallest = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < m.size(); ++k) {
    const double a = std::abs(m.data()[k]);
    if (a == 0.0) continue;
    largest = std::max(largest, a);
    smallest = std::min(smallest, a);
  }
  return largest == 0.0 ? 1.0 : largest / smallest;
}

// Of C: at most 3 rows, so the SVD is cheap whatever n is.
Eigen::VectorXd singular_values(const Matrix& m) { return Eigen::JacobiSVD<Matrix>(m).singularValues(); }

void check_range(const Matrix& m, int agent, const char* name, const DiagnosticThresholds& th,
                 std::vector<Diagnostic>& out) {
  const double range = dynamic_range(m);
  if (range > th.max_dynamic_range)
    out.push_back({agent_field(agent, name), "entries span " + sci(range) +
                                                 " (largest / smallest nonzero magnitude): the solve "
                                                 "will lose the small entries to rounding"});
}

void check_agent(const AgentModel& a, int k, const DiagnosticThresholds& th, std::vector<Diagnostic>& out) {
  const std::pair<const Matrix*, const char*> matrices[] = {
      {&a.A, "A"}, {&a.B, "B"}, {&a.Q, "Q"}, {&a.R, "R"}, {&a.Q_T, "Q_T"}};
  for (const auto& [m, name] : matrices) check_range(*m, k, name, th, out);

  // R is symmetric positive definite (validated): its singular values are its eigenvalues,
  // which are cheaper (a Jacobi SVD of a 1000 × 1000 R takes seconds).
  const Eigen::VectorXd r = Eigen::SelfAdjointEigenSolver<Matrix>(a.R, Eigen::EigenvaluesOnly).eigenvalues();
  const double condition = r.maxCoeff() / r.minCoeff();
  if (condition > th.max_condition_number)
    out.push_back({agent_field(k, "R"), "condition number " + sci(condition) +
                                            ": input weights this uneven make the QPs ill-conditioned"});

  const Eigen::VectorXd c = singular_values(a.C);
  int rank = 0;
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (c(i) > th.rank_tolerance * c(0)) ++rank;
  if (rank < a.C.rows())
    out.push_back({agent_field(k, "C"), "rank " + std::to_string(rank) + " < " + std::to_string(a.C.rows()) +
                                            " rows (e.g. a repeated row): distances between positions are "
                                            "measured in fewer dimensions than the positions have"});
}

}  // namespace

std::vector<Diagnostic> diagnose(const Problem& problem, const DiagnosticThresholds& thresholds) {
  std::vector<Diagnostic> out;
  for (int k = 0; k < problem.num_agents(); ++k) check_agent(problem.agents[k], k, thresholds, out);
  return out;
}

}  // namespace turboadmm
