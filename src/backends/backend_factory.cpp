#include "common/strings.hpp"
#include "turboadmm/backends/admm/admm_backend.hpp"
#include "turboadmm/backends/centralized/hpipm_backend.hpp"
#include "turboadmm/backends/centralized/mosek_backend.hpp"
#include "turboadmm/backends/centralized/osqp_backend.hpp"
#include "turboadmm/backends/centralized/piqp_backend.hpp"
#include "turboadmm/backends/centralized/proxqp_backend.hpp"
#include "turboadmm/backends/centralized/qpoases_backend.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

std::vector<std::string> backend_names() { return {"turbo", "hotstart", "base", "osqp", "proxqp", "piqp", "hpipm", "qpoases", "mosek"}; }

std::unique_ptr<QpBackend> make_backend(const std::string& name, const AdmmSettings& admm) {
  if (!is_admm_variant(name)) return make_backend(name);
  AdmmSettings s = admm;
  s.variant = admm_variant_from_string(name);
  return std::make_unique<AdmmBackend>(s);
}

std::unique_ptr<QpBackend> make_backend(const std::string& name) {
  if (is_admm_variant(name)) return make_backend(name, AdmmSettings{});
  if (name == "osqp") return std::make_unique<OsqpBackend>();
  if (name == "proxqp") return std::make_unique<ProxqpBackend>();
  if (name == "piqp") return std::make_unique<PiqpBackend>();
  if (name == "hpipm") return std::make_unique<HpipmBackend>();
  if (name == "qpoases") return std::make_unique<QpoasesBackend>();
  if (name == "mosek") return std::make_unique<MosekBackend>();
  throw InvalidInputError("solver", "unknown solver '" + name + "' (known: " + detail::join(backend_names()) + ")");
}

}  // namespace turboadmm
