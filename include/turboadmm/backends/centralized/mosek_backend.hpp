#pragma once
// MOSEK's interior-point optimizer on the centralized QP (the paper's MOSEK baseline), an
// optional backend: MOSEK needs a licence. The library (libmosek64, from the PyPI `Mosek`
// wheel that scripts/setup.sh installs, or a MOSEK distribution) is loaded at run time, so
// TurboADMM builds and runs without it; setup() throws SolverUnavailableError with MOSEK's
// own reason (no library, no licence file, expired licence, …) when it cannot run.
//
// Not exercised on the reference machine, which has no licence: only loading, the licence
// check and the error path run in its tests (the KKT test runs where a licence exists).

#include <memory>
#include <string>

#include "turboadmm/backends/qp_backend.hpp"

namespace turboadmm {

struct MosekSettings {
  // libmosek64 to load; empty: $TURBOADMM_MOSEK_LIBRARY, else the wheel found at configure
  // time, else "libmosek64.so" on the loader's search path.
  std::string library;
  int threads = 1;              // MSK_IPAR_NUM_THREADS (the other baselines are single-threaded)
  int max_iterations = 400;     // MSK_IPAR_INTPNT_MAX_ITERATIONS
  double tol_pfeas = 1e-8;      // MSK_DPAR_INTPNT_QO_TOL_PFEAS / DFEAS / REL_GAP (MOSEK's defaults)
  double tol_dfeas = 1e-8;
  double tol_rel_gap = 1e-8;
  void validate() const;  // throws InvalidInputError
};

// Whether MOSEK can run here, and if not why (its response code and description).
struct MosekAvailability {
  bool available = false;
  std::string library;  // the file loaded (or tried)
  std::string version;  // "11.2.9" when the library loaded
  std::string reason;   // empty when available
};
MosekAvailability mosek_availability(const std::string& library = "");

class MosekBackend final : public QpBackend {
 public:
  explicit MosekBackend(MosekSettings settings = {});
  ~MosekBackend() override;
  std::string name() const override { return "mosek"; }
  void setup(const Problem& problem) override;  // throws SolverUnavailableError
  QpSolveResult solve(const Linearization& linearization, const Trajectory& linearization_point) override;
  const MosekSettings& settings() const { return settings_; }

 private:
  struct Impl;
  MosekSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace turboadmm
