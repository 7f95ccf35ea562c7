#include "turboadmm/backends/backend_spec.hpp"

#include <cstdlib>
#include <functional>
#include <map>

#include "common/strings.hpp"
#include "turboadmm/backends/centralized/hpipm_backend.hpp"
#include "turboadmm/backends/centralized/mosek_backend.hpp"
#include "turboadmm/backends/centralized/osqp_backend.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

// One setter per key; each parses its own value (the key is passed for error messages).
template <class Settings>
using Setter = std::function<void(Settings&, const std::string& key, const std::string& value)>;
template <class Settings>
using Setters = std::map<std::string, Setter<Settings>>;

[[noreturn]] void bad_value(const std::string& key, const std::string& value, const char* what) {
  throw InvalidInputError("solver option " + key, "'" + value + "' is not " + what);
}

double to_double(const std::string& key, const std::string& v) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0') bad_value(key, v, "a number");
  return x;
}

long to_long(const std::string& key, const std::string& v) {
  char* end = nullptr;
  const long x = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0') bad_value(key, v, "an integer");
  return x;
}

bool to_bool(const std::string& key, const std::string& v) {
  if (v == "1" || v == "true" || v == "on") return true;
  if (v == "0" || v == "false" || v == "off") return false;
  bad_value(key, v, "a boolean (0/1/true/false)");
}

// Field setters, so each table line names a settings field once.
template <class S, class T>
Setter<S> number(T S::*field) {
  return [field](S& s, const std::string& key, const std::string& v) { s.*field = static_cast<T>(to_double(key, v)); };
}
template <class S, class T>
Setter<S> integer(T S::*field) {
  return [field](S& s, const std::string& key, const std::string& v) { s.*field = static_cast<T>(to_long(key, v)); };
}
template <class S>
Setter<S> flag(bool S::*field) {
  return [field](S& s, const std::string& key, const std::string& v) { s.*field = to_bool(key, v); };
}

const Setters<OsqpSettings>& osqp_setters() {
  using S = OsqpSettings;
  static const Setters<S> table{
      {"eps_abs", number(&S::eps_abs)},
      {"eps_rel", number(&S::eps_rel)},
      {"rho", number(&S::rho)},
      {"adaptive_rho", flag(&S::adaptive_rho)},
      {"polish", flag(&S::polish)},
      {"polish_refine_iterations", integer(&S::polish_refine_iterations)},
      {"max_iterations", integer(&S::max_iterations)},
      {"time_limit_s", number(&S::time_limit_s)},
      {"warm_start", flag(&S::warm_start)},
      {"check_termination", integer(&S::check_termination)},
      {"collision_margin", number(&S::collision_margin)},
  };
  return table;
}

const Setters<HpipmSettings>& hpipm_setters() {
  using S = HpipmSettings;
  static const Setters<S> table{
      {"mode", [](S& s, const std::string&, const std::string& v) { s.mode = hpipm_mode_from_string(v); }},
      {"max_iterations", integer(&S::max_iterations)},
      {"mu0", number(&S::mu0)},
      {"tol_stat", number(&S::tol_stat)},
      {"tol_eq", number(&S::tol_eq)},
      {"tol_ineq", number(&S::tol_ineq)},
      {"tol_comp", number(&S::tol_comp)},
      {"warm_start", flag(&S::warm_start)},
      {"eliminate_initial_state", flag(&S::eliminate_initial_state)},
  };
  return table;
}

const Setters<MosekSettings>& mosek_setters() {
  using S = MosekSettings;
  static const Setters<S> table{
      {"library", [](S& s, const std::string&, const std::string& v) { s.library = v; }},
      {"threads", integer(&S::threads)},
      {"max_iterations", integer(&S::max_iterations)},
      {"tol_pfeas", number(&S::tol_pfeas)},
      {"tol_dfeas", number(&S::tol_dfeas)},
      {"tol_rel_gap", number(&S::tol_rel_gap)},
  };
  return table;
}

const Setters<AdmmSettings>& admm_setters() {
  using S = AdmmSettings;
  static const Setters<S> table{
      {"rho", number(&S::rho)},
      {"over_relaxation", number(&S::over_relaxation)},
      {"eps_abs", number(&S::eps_abs)},
      {"eps_rel", number(&S::eps_rel)},
      {"max_iterations", integer(&S::max_iterations)},
      {"time_limit_s", number(&S::time_limit_s)},
      {"threads", integer(&S::threads)},
      {"projection",
       [](S& s, const std::string& key, const std::string& v) {
         if (v == "half-space") s.projection = PairProjection::HalfSpace;
         else if (v == "exact") s.projection = PairProjection::Exact;
         else bad_value(key, v, "half-space or exact");
       }},
      {"collision_margin", number(&S::collision_margin)},
      {"carry_over", flag(&S::carry_over)},
      {"working_set_reuse", flag(&S::working_set_reuse)},
      {"riccati_shortcut", flag(&S::riccati_shortcut)},
  };
  return table;
}

template <class S>
std::vector<std::string> keys_of(const Setters<S>& table) {
  std::vector<std::string> keys;
  for (const auto& entry : table) keys.push_back(entry.first);
  return keys;
}

template <class S>
S apply(const BackendSpec& spec, const Setters<S>& table, S settings) {
  for (const auto& [key, value] : spec.options) {
    const auto it = table.find(key);
    if (it == table.end())
      throw InvalidInputError("solver " + spec.solver,
                              "unknown option '" + key + "' (known: " + detail::join(keys_of(table)) + ")");
    it->second(settings, key, value);
  }
  return settings;
}

}  // namespace

BackendSpec parse_backend_spec(const std::string& spec) {
  BackendSpec out;
  std::size_t start = 0;
  bool first = true;
  while (start <= spec.size()) {
    const std::size_t colon = spec.find(':', start);
    const std::string part = spec.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    if (first) {
      if (part.empty()) throw InvalidInputError("solver", "empty solver name in '" + spec + "'");
      out.solver = part;
      first = false;
    } else {
      const std::size_t eq = part.find('=');
      if (eq == std::string::npos || eq == 0)
        throw InvalidInputError("solver " + out.solver, "expected key=value, got '" + part + "' in '" + spec + "'");
      out.options.emplace_back(part.substr(0, eq), part.substr(eq + 1));
    }
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return out;
}

std::vector<std::string> backend_option_keys(const std::string& solver) {
  if (is_admm_variant(solver)) return keys_of(admm_setters());
  if (solver == "osqp") return keys_of(osqp_setters());
  if (solver == "hpipm") return keys_of(hpipm_setters());
  if (solver == "mosek") return keys_of(mosek_setters());
  return {};
}

std::unique_ptr<QpBackend> make_backend_from_spec(const std::string& text, const AdmmSettings& admm) {
  const BackendSpec spec = parse_backend_spec(text);
  if (is_admm_variant(spec.solver)) return make_backend(spec.solver, apply(spec, admm_setters(), admm));
  if (spec.solver == "osqp") return std::make_unique<OsqpBackend>(apply(spec, osqp_setters(), OsqpSettings{}));
  if (spec.solver == "hpipm") return std::make_unique<HpipmBackend>(apply(spec, hpipm_setters(), HpipmSettings{}));
  if (spec.solver == "mosek") return std::make_unique<MosekBackend>(apply(spec, mosek_setters(), MosekSettings{}));
  if (!spec.options.empty())
    throw InvalidInputError("solver " + spec.solver, "takes no options here (given '" + spec.options[0].first + "')");
  return make_backend(spec.solver);
}

}  // namespace turboadmm
