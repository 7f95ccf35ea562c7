// turboadmm._core: the C++ library seen from Python (wrapped by python/turboadmm/).
#include "bindings.hpp"
#include "turboadmm/version.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "TurboADMM C++ core: problems, scenarios, the SQP solver and its QP backends.";
  m.attr("__version__") = TURBOADMM_VERSION;
  turboadmm::python::bind_errors(m);
  turboadmm::python::bind_problem(m);
  turboadmm::python::bind_solver(m);
  turboadmm::python::bind_mpc(m);
}
