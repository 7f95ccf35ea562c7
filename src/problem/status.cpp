#include "turboadmm/problem/status.hpp"

namespace turboadmm {

const char* to_string(Status status) {
  switch (status) {
    case Status::Unsolved: return "unsolved";
    case Status::Solved: return "solved";
    case Status::Inaccurate: return "inaccurate";
    case Status::MaxIterations: return "max_iterations";
    case Status::TimeLimit: return "time_limit";
    case Status::Interrupted: return "interrupted";
    case Status::PrimalInfeasible: return "primal_infeasible";
    case Status::LocallyInfeasible: return "locally_infeasible";
    case Status::DualInfeasible: return "dual_infeasible";
    case Status::InvalidInput: return "invalid_input";
    case Status::NumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

}  // namespace turboadmm
