// The backend registry (registry.hpp): one entry per backend with its option table, from
// which names, specs, option listings and factories are all derived.
#include "turboadmm/backends/registry.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <set>

#include "common/strings.hpp"
#include "turboadmm/backends/centralized/hpipm_backend.hpp"
#include "turboadmm/backends/centralized/mosek_backend.hpp"
#include "turboadmm/backends/centralized/osqp_backend.hpp"
#include "turboadmm/backends/centralized/piqp_backend.hpp"
#include "turboadmm/backends/centralized/proxqp_backend.hpp"
#include "turboadmm/backends/centralized/qpoases_backend.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

namespace {

// ---- values ----------------------------------------------------------------------------

[[noreturn]] void bad_value(const std::string& key, const std::string& value, const std::string& what) {
  throw InvalidInputError("solver option " + key, "'" + value + "' is not " + what);
}

// The whole text as a double; overflow, NaN and (unless `allow_infinity`) ±inf are refused.
double parse_number(const std::string& key, const std::string& v, bool allow_infinity) {
  if (allow_infinity && (v == "inf" || v == "+inf")) return std::numeric_limits<double>::infinity();
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(v.c_str(), &end);
  const bool whole = !v.empty() && end == v.c_str() + v.size() && !std::isspace(static_cast<unsigned char>(v[0]));
  if (!whole) bad_value(key, v, allow_infinity ? "a number (or inf)" : "a number");
  if (!std::isfinite(x) || (errno == ERANGE && std::abs(x) > 1.0))
    bad_value(key, v, allow_infinity ? "a finite number (or inf)" : "a finite number");
  return x;
}

template <class T>
T parse_integer(const std::string& key, const std::string& v) {
  long long x = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  const std::string range =
      "an integer in [" + std::to_string(std::numeric_limits<T>::min()) + ", " + std::to_string(std::numeric_limits<T>::max()) + "]";
  if (v.empty() || end != v.data() + v.size() || ec == std::errc::invalid_argument) bad_value(key, v, "an integer");
  if (ec == std::errc::result_out_of_range || x < static_cast<long long>(std::numeric_limits<T>::min()) ||
      x > static_cast<long long>(std::numeric_limits<T>::max()))
    bad_value(key, v, range);
  return static_cast<T>(x);
}

bool parse_bool(const std::string& key, const std::string& v) {
  if (v == "1" || v == "true" || v == "on") return true;
  if (v == "0" || v == "false" || v == "off") return false;
  bad_value(key, v, "a boolean (0/1/true/false/on/off)");
}

// Shortest text that reads back to the same double; "inf" for infinity.
std::string format_number(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), x);
  return std::string(buf, res.ptr);
}

// ---- option tables ---------------------------------------------------------------------

// One settings field: how to set it from spec text and how to show its default.
template <class S>
struct Option {
  std::string key, help;
  std::function<void(S&, const std::string& value)> set;
  std::function<std::string(const S&)> get;
};
template <class S>
using OptionTable = std::vector<Option<S>>;

// Accessors to a field, so that nested fields ("qp.preset") are one lambda away.
template <class S, class T>
auto field(T S::*member) {
  return [member](auto& s) -> auto& { return s.*member; };
}

template <class S, class Access>
Option<S> number(const std::string& key, Access access, const std::string& help, bool allow_infinity = false) {
  return {key, help, [=](S& s, const std::string& v) { access(s) = parse_number(key, v, allow_infinity); },
          [=](const S& s) { return format_number(access(s)); }};
}
template <class S, class Access>
Option<S> time_limit(const std::string& key, Access access, const std::string& help) {
  return number<S>(key, access, help, /*allow_infinity=*/true);
}
template <class S, class Access>
Option<S> integer(const std::string& key, Access access, const std::string& help) {
  using T = std::decay_t<decltype(access(std::declval<S&>()))>;
  return {key, help, [=](S& s, const std::string& v) { access(s) = parse_integer<T>(key, v); },
          [=](const S& s) { return std::to_string(access(s)); }};
}
template <class S, class Access>
Option<S> flag(const std::string& key, Access access, const std::string& help) {
  return {key, help, [=](S& s, const std::string& v) { access(s) = parse_bool(key, v); },
          [=](const S& s) { return std::string(access(s) ? "true" : "false"); }};
}
template <class S, class Access>
Option<S> text(const std::string& key, Access access, const std::string& help) {
  return {key, help, [=](S& s, const std::string& v) { access(s) = v; }, [=](const S& s) { return access(s); }};
}
// An enum field whose values are named by to_string(E).
template <class S, class Access, class E>
Option<S> choice(const std::string& key, Access access, std::vector<E> values, const std::string& help) {
  std::vector<std::string> names;
  for (E e : values) names.emplace_back(to_string(e));
  const std::string listed = detail::join(names, ", ");
  return {key, help + " (" + detail::join(names, " | ") + ")",
          [=](S& s, const std::string& v) {
            const auto it = std::find(names.begin(), names.end(), v);
            if (it == names.end()) bad_value(key, v, "one of " + listed);
            access(s) = values[static_cast<std::size_t>(it - names.begin())];
          },
          [=](const S& s) { return std::string(to_string(access(s))); }};
}

OptionTable<AdmmSettings> admm_options() {
  using S = AdmmSettings;
  auto qp = [](auto member) { return [member](auto& s) -> auto& { return s.qp.*member; }; };
  return {
      number<S>("rho", field(&S::rho), "ADMM penalty ρ of the ½-scaled cost (the paper's 25 is 12.5 here)"),
      number<S>("over_relaxation", field(&S::over_relaxation), "over-relaxation α in (0, 2)"),
      number<S>("eps_abs", field(&S::eps_abs), "absolute tolerance of the inf-norm residuals"),
      number<S>("eps_rel", field(&S::eps_rel), "relative tolerance of the residuals"),
      integer<S>("max_iterations", field(&S::max_iterations), "ADMM iterations per QP"),
      time_limit<S>("time_limit_s", field(&S::time_limit_s), "time limit per QP, s (inf: none)"),
      integer<S>("threads", field(&S::threads), "OpenMP threads over agents and pairs"),
      choice<S>("projection", field(&S::projection), std::vector{PairProjection::HalfSpace, PairProjection::Exact},
                "pair set"),
      number<S>("collision_margin", field(&S::collision_margin),
                "pair sets keep d_safe + margin, m (negative: automatic, 2·√d_p·eps_abs)"),
      flag<S>("carry_over", field(&S::carry_over), "start each SQP iteration from the last consensus and duals"),
      flag<S>("working_set_reuse", field(&S::working_set_reuse), "turbo: try the working-set maps first"),
      flag<S>("riccati_shortcut", field(&S::riccati_shortcut), "turbo: try the LQR solution first"),
      flag<S>("record_history", field(&S::record_history), "keep the residuals of every ADMM iteration"),
      choice<S>("qp.form", qp(&AgentQpOptions::form), std::vector{AgentQpForm::Condensed, AgentQpForm::Sparse},
                "agent QP given to qpOASES"),
      choice<S>("qp.preset", qp(&AgentQpOptions::preset),
                std::vector{QpoasesPreset::Mpc, QpoasesPreset::Default, QpoasesPreset::Reliable}, "qpOASES options"),
      integer<S>("qp.init_max_iterations", qp(&AgentQpOptions::init_max_iterations), "qpOASES nWSR of init()"),
      integer<S>("qp.hotstart_max_iterations", qp(&AgentQpOptions::hotstart_max_iterations),
                 "qpOASES nWSR of hotstart(); reaching it falls back to init()"),
      integer<S>("qp.working_set_maps", qp(&AgentQpOptions::working_set_maps),
                 "turbo: explicit solution maps kept per agent (the last working sets)"),
      integer<S>("qp.predicted_working_sets", qp(&AgentQpOptions::predicted_working_sets),
                 "turbo: active-set steps on the maps before qpOASES runs (0: none)"),
      flag<S>("qp.dual_active_set", qp(&AgentQpOptions::dual_active_set),
              "turbo: then the dual active-set method on the maps before qpOASES runs"),
  };
}

OptionTable<OsqpSettings> osqp_options() {
  using S = OsqpSettings;
  return {
      number<S>("eps_abs", field(&S::eps_abs), "absolute tolerance"),
      number<S>("eps_rel", field(&S::eps_rel), "relative tolerance"),
      number<S>("rho", field(&S::rho), "initial ADMM step ρ"),
      flag<S>("adaptive_rho", field(&S::adaptive_rho), "OSQP's adaptive ρ"),
      flag<S>("polish", field(&S::polish), "polish the solution (active-set refinement)"),
      integer<S>("polish_refine_iterations", field(&S::polish_refine_iterations), "iterative refinement steps of polishing"),
      integer<S>("max_iterations", field(&S::max_iterations), "OSQP iterations per QP"),
      number<S>("time_limit_s", field(&S::time_limit_s), "time limit per QP, s (0: none)"),
      flag<S>("warm_start", field(&S::warm_start), "start from the previous SQP iteration's primal and dual"),
      integer<S>("check_termination", field(&S::check_termination), "test termination every this many iterations"),
      number<S>("collision_margin", field(&S::collision_margin), "pair rows ask for d_safe + margin, m"),
  };
}

OptionTable<ProxqpSettings> proxqp_options() {
  using S = ProxqpSettings;
  return {
      number<S>("eps_abs", field(&S::eps_abs), "absolute tolerance"),
      number<S>("eps_rel", field(&S::eps_rel), "relative tolerance"),
      integer<S>("max_iterations", field(&S::max_iterations), "ProxQP iterations per QP"),
      flag<S>("warm_start", field(&S::warm_start), "start from the previous result (stalls on crossing-14)"),
  };
}

OptionTable<PiqpSettings> piqp_options() {
  using S = PiqpSettings;
  return {
      number<S>("eps_abs", field(&S::eps_abs), "absolute tolerance (residuals and gap)"),
      number<S>("eps_rel", field(&S::eps_rel), "relative tolerance"),
      integer<S>("max_iterations", field(&S::max_iterations), "interior-point iterations per QP"),
  };
}

OptionTable<HpipmSettings> hpipm_options() {
  using S = HpipmSettings;
  return {
      choice<S>("mode", field(&S::mode),
                std::vector{HpipmMode::SpeedAbs, HpipmMode::Speed, HpipmMode::Balance, HpipmMode::Robust},
                "HPIPM's preset"),
      integer<S>("max_iterations", field(&S::max_iterations), "interior-point iterations per QP"),
      number<S>("mu0", field(&S::mu0), "initial barrier parameter"),
      number<S>("tol_stat", field(&S::tol_stat), "stationarity tolerance"),
      number<S>("tol_eq", field(&S::tol_eq), "equality (dynamics) tolerance"),
      number<S>("tol_ineq", field(&S::tol_ineq), "inequality tolerance"),
      number<S>("tol_comp", field(&S::tol_comp), "complementarity tolerance"),
      flag<S>("warm_start", field(&S::warm_start), "primal warm start from the linearization point"),
      flag<S>("eliminate_initial_state", field(&S::eliminate_initial_state), "x_0 folded into b_0 (else a box)"),
  };
}

OptionTable<QpoasesSettings> qpoases_options() {
  using S = QpoasesSettings;
  return {
      integer<S>("max_variables", field(&S::max_variables), "setup() refuses larger QPs (dense storage)"),
      integer<S>("max_working_set_changes", field(&S::max_working_set_changes), "nWSR per solve (0: 5 × (variables + rows))"),
  };
}

OptionTable<MosekSettings> mosek_options() {
  using S = MosekSettings;
  return {
      text<S>("library", field(&S::library), "libmosek64 to load (empty: $TURBOADMM_MOSEK_LIBRARY, then the wheel)"),
      integer<S>("threads", field(&S::threads), "MOSEK's threads"),
      integer<S>("max_iterations", field(&S::max_iterations), "interior-point iterations per QP"),
      number<S>("tol_pfeas", field(&S::tol_pfeas), "primal feasibility tolerance"),
      number<S>("tol_dfeas", field(&S::tol_dfeas), "dual feasibility tolerance"),
      number<S>("tol_rel_gap", field(&S::tol_rel_gap), "relative gap tolerance"),
  };
}

template <class S>
std::vector<BackendOption> describe(const OptionTable<S>& table) {
  const S defaults{};
  std::vector<BackendOption> out;
  for (const Option<S>& o : table) out.push_back({o.key, o.get(defaults), o.help});
  return out;
}

template <class S>
std::string known_keys(const OptionTable<S>& table) {
  std::vector<std::string> keys;
  for (const Option<S>& o : table) keys.push_back(o.key);
  return detail::join(keys);
}

// Applies the spec's options in order (each key once), then validates the settings whole.
template <class S>
S apply(const BackendSpec& spec, const OptionTable<S>& table, S settings) {
  std::set<std::string> given;
  for (const auto& [key, value] : spec.options) {
    // C++17 lambdas cannot capture structured bindings (clang rejects it): capture a reference.
    const std::string& wanted = key;
    const auto it = std::find_if(table.begin(), table.end(), [&](const Option<S>& o) { return o.key == wanted; });
    if (it == table.end())
      throw InvalidInputError("solver " + spec.solver, "unknown option '" + key + "' (known: " + known_keys(table) + ")");
    if (!given.insert(key).second)
      throw InvalidInputError("solver " + spec.solver, "option '" + key + "' given twice");
    it->set(settings, value);
  }
  settings.validate();
  return settings;
}

// ---- the registry ----------------------------------------------------------------------

struct Entry {
  BackendInfo info;
  std::function<std::unique_ptr<QpBackend>(const BackendSpec&, const AdmmSettings* admm)> make;
  std::function<BackendAvailability()> availability = [] { return BackendAvailability{}; };
};

Entry admm_entry(AdmmVariant variant, const std::string& description) {
  const std::string name = to_string(variant);
  return {{name, BackendKind::Admm, description, describe(admm_options())},
          [variant](const BackendSpec& spec, const AdmmSettings* admm) -> std::unique_ptr<QpBackend> {
            AdmmSettings base = admm ? *admm : AdmmSettings{};
            base.variant = variant;
            return std::make_unique<AdmmBackend>(apply(spec, admm_options(), base));
          }};
}

template <class Backend, class S>
Entry centralized_entry(const std::string& name, const std::string& description, OptionTable<S> (*options)()) {
  return {{name, BackendKind::Centralized, description, describe(options())},
          [options](const BackendSpec& spec, const AdmmSettings* admm) -> std::unique_ptr<QpBackend> {
            if (admm)
              throw InvalidInputError("admm", "ADMM settings were given, but " + spec.solver +
                                                  " is a centralized solver (ADMM solvers: turbo, hotstart, base)");
            return std::make_unique<Backend>(apply(spec, options(), S{}));
          }};
}

const std::vector<Entry>& registry() {
  static const std::vector<Entry> entries = [] {
    std::vector<Entry> e;
    e.push_back(admm_entry(AdmmVariant::Turbo, "TurboADMM: per-agent qpOASES hotstarted, Riccati warm start, shortcuts"));
    e.push_back(admm_entry(AdmmVariant::Hotstart, "ADMM ablation: per-agent qpOASES init() once, then hotstart()"));
    e.push_back(admm_entry(AdmmVariant::Base, "ADMM ablation: per-agent qpOASES cold init() every iteration"));
    e.push_back(centralized_entry<OsqpBackend>("osqp", "OSQP 1.0 (ADMM, sparse LDL) on the centralized QP", osqp_options));
    e.push_back(centralized_entry<ProxqpBackend>("proxqp", "ProxQP (proximal augmented Lagrangian, sparse)", proxqp_options));
    e.push_back(centralized_entry<PiqpBackend>("piqp", "PIQP (proximal interior point, sparse): stands in for MOSEK", piqp_options));
    e.push_back(centralized_entry<HpipmBackend>("hpipm", "HPIPM (OCP interior point; the wheel's GENERIC BLASFEO)", hpipm_options));
    e.push_back(centralized_entry<QpoasesBackend>("qpoases", "qpOASES dense on the whole QP (small problems only)", qpoases_options));
    Entry mosek = centralized_entry<MosekBackend>("mosek", "MOSEK interior point (optional: needs libmosek64 and a licence)", mosek_options);
    mosek.availability = [] {
      const MosekAvailability a = mosek_availability();
      return BackendAvailability{a.available, a.reason};
    };
    e.push_back(std::move(mosek));
    return e;
  }();
  return entries;
}

const Entry& entry(const std::string& name) {
  for (const Entry& e : registry())
    if (e.info.name == name) return e;
  throw InvalidInputError("solver", "unknown solver '" + name + "' (known: " + detail::join(backend_names()) + ")");
}

}  // namespace

const char* to_string(BackendKind kind) { return kind == BackendKind::Admm ? "admm" : "centralized"; }

const std::vector<BackendInfo>& backend_infos() {
  static const std::vector<BackendInfo> infos = [] {
    std::vector<BackendInfo> out;
    for (const Entry& e : registry()) out.push_back(e.info);
    return out;
  }();
  return infos;
}

const BackendInfo& backend_info(const std::string& name) { return entry(name).info; }

BackendAvailability backend_availability(const std::string& name) { return entry(name).availability(); }

std::vector<std::string> backend_names() {
  std::vector<std::string> names;
  for (const Entry& e : registry()) names.push_back(e.info.name);
  return names;
}

std::vector<std::string> backend_option_keys(const std::string& name) {
  std::vector<std::string> keys;
  for (const BackendOption& o : backend_info(name).options) keys.push_back(o.key);
  return keys;
}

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

std::string to_string(const BackendSpec& spec) {
  std::string out = spec.solver;
  for (const auto& [key, value] : spec.options) out += ":" + key + "=" + value;
  return out;
}

std::unique_ptr<QpBackend> make_backend(const std::string& spec) {
  const BackendSpec parsed = parse_backend_spec(spec);
  return entry(parsed.solver).make(parsed, nullptr);
}

std::unique_ptr<QpBackend> make_backend(const std::string& spec, const AdmmSettings& admm) {
  const BackendSpec parsed = parse_backend_spec(spec);
  return entry(parsed.solver).make(parsed, &admm);
}

}  // namespace turboadmm
