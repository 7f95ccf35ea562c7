#include "agent_views.hpp"

#include <unordered_map>

namespace py = pybind11;

namespace turboadmm::python {
namespace {

// Live views per array (address of the Eigen member). Touched only under the GIL.
std::unordered_map<const void*, int>& live_views() {
  static std::unordered_map<const void*, int> counts;
  return counts;
}

// What a view's base object holds: the agent wrapper (kept alive) and the array it counts.
struct ViewToken {
  py::object agent;
  const void* member;
};

py::capsule token_for(py::object self, const void* member) {
  ++live_views()[member];
  return py::capsule(new ViewToken{std::move(self), member}, [](void* p) {
    auto* token = static_cast<ViewToken*>(p);
    if (--live_views()[token->member] == 0) live_views().erase(token->member);
    delete token;
  });
}

bool has_live_view(const void* member) { return live_views().count(member) != 0; }

std::string shape_text(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

template <class T>
void assign(T& member, const T& value, const std::string& field) {
  if (member.rows() != value.rows() || member.cols() != value.cols()) {
    if (has_live_view(&member))
      throw py::value_error(field + ": cannot change shape from " + shape_text(member.rows(), member.cols()) +
                            " to " + shape_text(value.rows(), value.cols()) +
                            " while a numpy view of it is alive (delete the view first)");
  }
  member = value;  // same shape: Eigen copies in place, views stay valid
}

}  // namespace

py::array view_of(py::object self, Matrix& m) {
  const auto d = static_cast<py::ssize_t>(sizeof(double));
  return py::array(py::dtype::of<double>(), {m.rows(), m.cols()}, {d, d * m.rows()}, m.data(),
                   token_for(std::move(self), &m));
}

py::array view_of(py::object self, Vector& v) {
  return py::array(py::dtype::of<double>(), {v.size()}, {static_cast<py::ssize_t>(sizeof(double))}, v.data(),
                   token_for(std::move(self), &v));
}

void assign_array(Matrix& member, const Matrix& value, const std::string& field) { assign(member, value, field); }
void assign_array(Vector& member, const Vector& value, const std::string& field) { assign(member, value, field); }

void assign_agent(AgentModel& dst, const AgentModel& src) {
  for (const auto& f : kMatrixFields) assign(dst.*f.member, src.*f.member, f.name);
  for (const auto& f : kVectorFields) assign(dst.*f.member, src.*f.member, f.name);
  dst.name = src.name;
}

void ensure_unreferenced(const std::vector<AgentModel>& agents, const std::string& operation) {
  const py::detail::type_info* type = py::detail::get_type_info(typeid(AgentModel));
  for (std::size_t k = 0; k < agents.size(); ++k)
    if (py::detail::get_object_handle(&agents[k], type))
      throw std::runtime_error("problem.agents." + operation + ": agents[" + std::to_string(k) +
                               "] (or a numpy view of it) is still held by a Python variable, and this "
                               "would move or destroy it; delete that reference first, or build the "
                               "agent list before the Problem");
}

}  // namespace turboadmm::python
