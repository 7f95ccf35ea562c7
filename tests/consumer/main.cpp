// Solves crossing-2 through the installed package; exit code 0 only if solved collision-free.
#include <turboadmm/turboadmm.hpp>

#include <iostream>

int main() {
  const turboadmm::Problem problem = turboadmm::make_crossing(2, 1);
  const turboadmm::SqpResult result = turboadmm::solve(problem, "osqp");
  std::cout << "consumer: " << turboadmm::to_string(result.status) << ", min separation "
            << result.min_separation.distance << " (TurboADMM " << TURBOADMM_VERSION << ")\n";
  return turboadmm::is_solved(result.status) && result.min_separation.distance >= problem.d_safe - 1e-6 ? 0 : 1;
}
