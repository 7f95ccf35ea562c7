#include <cmath>

#include "turboadmm/backends/admm/admm_backend.hpp"
#include "turboadmm/errors.hpp"

namespace turboadmm {

const char* to_string(AdmmVariant variant) {
  switch (variant) {
    case AdmmVariant::Base: return "base";
    case AdmmVariant::Hotstart: return "hotstart";
    case AdmmVariant::Turbo: return "turbo";
  }
  return "unknown";
}

AdmmVariant admm_variant_from_string(const std::string& name) {
  for (AdmmVariant v : {AdmmVariant::Base, AdmmVariant::Hotstart, AdmmVariant::Turbo})
    if (name == to_string(v)) return v;
  throw InvalidInputError("admm.variant", "unknown variant '" + name + "' (expected base, hotstart or turbo)");
}

void AdmmSettings::validate() const {
  if (!(rho > 0.0) || !std::isfinite(rho)) throw InvalidInputError("admm.rho", "must be finite and > 0");
  if (!(over_relaxation > 0.0 && over_relaxation < 2.0))
    throw InvalidInputError("admm.over_relaxation", "must be in (0, 2)");
  if (!(eps_abs >= 0.0) || !(eps_rel >= 0.0) || !std::isfinite(eps_abs) || !std::isfinite(eps_rel))
    throw InvalidInputError("admm.eps_abs", "eps_abs and eps_rel must be finite and >= 0");
  if (eps_abs == 0.0 && eps_rel == 0.0) throw InvalidInputError("admm.eps_abs", "eps_abs and eps_rel are both 0");
  if (max_iterations < 1) throw InvalidInputError("admm.max_iterations", "must be >= 1");
  if (!(time_limit_s > 0.0)) throw InvalidInputError("admm.time_limit_s", "must be > 0");
  if (threads < 0) throw InvalidInputError("admm.threads", "must be >= 0 (0: as many as cores are free)");
  if (std::isnan(collision_margin) || std::isinf(collision_margin))
    throw InvalidInputError("admm.collision_margin", "must be finite (negative: automatic)");
  if (qp.init_max_iterations < 1) throw InvalidInputError("admm.qp.init_max_iterations", "must be >= 1");
  if (qp.hotstart_max_iterations < 0) throw InvalidInputError("admm.qp.hotstart_max_iterations", "must be >= 0");
  if (qp.working_set_maps < 1) throw InvalidInputError("admm.qp.working_set_maps", "must be >= 1");
  if (qp.predicted_working_sets < 0) throw InvalidInputError("admm.qp.predicted_working_sets", "must be >= 0");
}

double AdmmSettings::margin(int position_dim) const {
  if (collision_margin >= 0.0) return collision_margin;
  return 2.0 * std::sqrt(static_cast<double>(position_dim)) * eps_abs;
}

}  // namespace turboadmm
