#pragma once
// The one table of QP backends. Everything that names, lists, configures or builds a
// backend reads it: make_backend, solver specs, `turboadmm solvers`, the Python bindings
// and the benchmarks.
//
// A backend is built from a *solver spec*, a string:
//   "osqp"                                     the backend with its defaults
//   "osqp:eps_abs=1e-4:collision_margin=2e-4"  settings as key=value after colons
//   "hpipm:mode=robust:max_iterations=50"
//   "turbo:rho=12.5:over_relaxation=1:threads=2"
// Keys are the field names of the backend's settings struct (OsqpSettings, AdmmSettings, …;
// nested ones dotted: "qp.preset"). Numbers must be finite (only time limits take "inf"),
// integers must fit their field, booleans are 0/1/true/false/on/off, and the settings are
// validated as a whole. Unknown solvers, keys or bad values throw InvalidInputError naming
// them and listing what exists.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "turboadmm/backends/admm/admm_backend.hpp"
#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {

enum class BackendKind {
  Admm,         // the QP decomposed by agents (TurboADMM and its ablation variants)
  Centralized,  // one solver on the whole centralized QP
};
const char* to_string(BackendKind kind);  // "admm" / "centralized"

struct BackendOption {
  std::string key;            // as written in a spec
  std::string default_value;  // the settings struct's default, as a spec value
  std::string help;           // one line
};

struct BackendAvailability {
  bool available = true;
  std::string reason;  // why it cannot run here, when !available
};

struct BackendInfo {
  std::string name;
  BackendKind kind = BackendKind::Centralized;
  std::string description;  // one line
  std::vector<BackendOption> options;
};

// The registered backends, in display order: turbo, hotstart, base, osqp, proxqp, piqp,
// hpipm, qpoases, mosek.
const std::vector<BackendInfo>& backend_infos();
// The entry named `name`; throws InvalidInputError listing the known names.
const BackendInfo& backend_info(const std::string& name);
// Whether `name` can run on this machine (MOSEK needs its library and a licence; the others
// are linked in). May load a library: call it to report, not in a loop.
BackendAvailability backend_availability(const std::string& name);

std::vector<std::string> backend_names();
std::vector<std::string> backend_option_keys(const std::string& name);  // throws for unknown names

struct BackendSpec {
  std::string solver;                                        // a name of backend_names()
  std::vector<std::pair<std::string, std::string>> options;  // in the order given
};
// Splits a spec; throws InvalidInputError on an empty name or a part that is not key=value.
// Does not check names or keys (make_backend does).
BackendSpec parse_backend_spec(const std::string& spec);
std::string to_string(const BackendSpec& spec);  // "name:key=value:…"

// The backend of `spec`, its settings validated; throws InvalidInputError.
std::unique_ptr<QpBackend> make_backend(const std::string& spec);
// For ADMM specs only: starts from `admm` (the variant comes from the spec's name), then
// applies the spec's options. Throws InvalidInputError for a centralized spec, whose
// settings are not AdmmSettings: explicit ADMM settings are never silently ignored.
std::unique_ptr<QpBackend> make_backend(const std::string& spec, const AdmmSettings& admm);

}  // namespace turboadmm
