// C++ InvalidInputError / ParseError become turboadmm.InvalidInputError (a ValueError) and
// turboadmm.ParseError (its subclass), SolverUnavailableError a RuntimeError, with the C++ what() as message and the field,
// file and line as attributes.
#include "bindings.hpp"
#include "turboadmm/errors.hpp"

namespace py = pybind11;

namespace turboadmm::python {
namespace {

// Created once at import and kept for the life of the process (the module never unloads).
PyObject* invalid_input_type = nullptr;
PyObject* parse_error_type = nullptr;
PyObject* unavailable_type = nullptr;

void raise(PyObject* type, const InvalidInputError& e, const ParseError* parse) {
  py::object error = py::reinterpret_borrow<py::object>(type)(e.what());
  error.attr("field") = e.field();
  if (parse) {
    error.attr("file") = parse->file();
    error.attr("line") = parse->line();
  }
  PyErr_SetObject(type, error.ptr());
}

}  // namespace

void bind_errors(py::module_& m) {
  invalid_input_type = PyErr_NewExceptionWithDoc(
      "turboadmm.InvalidInputError",
      "A problem, scenario or settings value was rejected; .field names it (e.g. 'agents[3].Q').",
      PyExc_ValueError, nullptr);
  parse_error_type = PyErr_NewExceptionWithDoc(
      "turboadmm.ParseError", "A scenario file could not be read or parsed; .file and .line say where.",
      invalid_input_type, nullptr);
  unavailable_type = PyErr_NewExceptionWithDoc(
      "turboadmm.SolverUnavailableError",
      "A backend cannot run here (its library is missing or, for MOSEK, no licence); .solver names it.",
      PyExc_RuntimeError, nullptr);
  m.attr("InvalidInputError") = py::handle(invalid_input_type);
  m.attr("SolverUnavailableError") = py::handle(unavailable_type);
  m.attr("ParseError") = py::handle(parse_error_type);

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParseError& e) {
      raise(parse_error_type, e, &e);
    } catch (const InvalidInputError& e) {
      raise(invalid_input_type, e, nullptr);
    } catch (const SolverUnavailableError& e) {
      py::object error = py::reinterpret_borrow<py::object>(unavailable_type)(e.what());
      error.attr("solver") = e.solver();
      PyErr_SetObject(unavailable_type, error.ptr());
    }
  });
}

}  // namespace turboadmm::python
