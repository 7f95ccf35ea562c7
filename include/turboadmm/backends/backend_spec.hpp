#pragma once
// A solver and its settings in one string, for command lines and benchmark tables:
//   "osqp"                                     the backend with its defaults
//   "osqp:eps_abs=1e-4:collision_margin=2e-4"  settings as key=value after colons
//   "hpipm:mode=speed_abs:max_iterations=50"
//   "turbo:rho=12.5:over_relaxation=1"
// Keys are the field names of the backend's settings struct (OsqpSettings, HpipmSettings,
// AdmmSettings); booleans are 0/1/true/false. Unknown solvers, keys or malformed values
// throw InvalidInputError naming them and listing the keys that exist.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "turboadmm/backends/admm/admm_backend.hpp"
#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {

struct BackendSpec {
  std::string solver;                                        // a name of backend_names()
  std::vector<std::pair<std::string, std::string>> options;  // in the order given
};

BackendSpec parse_backend_spec(const std::string& spec);  // throws InvalidInputError

// The backend of `spec`; ADMM variants start from `admm` (threads, …) and then apply the
// spec's options.
std::unique_ptr<QpBackend> make_backend_from_spec(const std::string& spec, const AdmmSettings& admm = {});

// The keys make_backend_from_spec accepts for `solver` (empty for solvers without options).
std::vector<std::string> backend_option_keys(const std::string& solver);

}  // namespace turboadmm
