// libFuzzer target: solver specs ("osqp:eps_abs=1e-4:…", backends/registry.hpp). Any spec
// either throws InvalidInputError / SolverUnavailableError or gives a backend that a small
// problem can be set up with; nothing else may happen.
#include <cstddef>
#include <cstdint>
#include <string>

#include "turboadmm/turboadmm.hpp"

namespace {

const turboadmm::Problem& small_problem() {
  static const turboadmm::Problem problem = [] {
    turboadmm::CrossingOptions options;
    options.horizon = 4;
    return turboadmm::make_crossing(2, 0, options);
  }();
  return problem;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string spec(reinterpret_cast<const char*>(data), size);
  try {
    const turboadmm::BackendSpec parsed = turboadmm::parse_backend_spec(spec);
    auto backend = turboadmm::make_backend(spec);
    // MOSEK's setup loads the library named by "library=": never a path the fuzzer chose.
    if (parsed.solver != "mosek") backend->setup(small_problem());
  } catch (const turboadmm::InvalidInputError&) {
  } catch (const turboadmm::SolverUnavailableError&) {
  }
  return 0;
}
