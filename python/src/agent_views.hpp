#pragma once
// Writable numpy views into agents, made safe. A view points into an Eigen member of an
// AgentModel, so it must never outlive that storage:
//  - an array whose view is alive keeps its shape (assigning another shape raises), and
//    same-shape assignments copy in place, so views see them;
//  - agents that Python still holds (directly or through a view) are never moved or
//    destroyed by problem.agents (append, insert, pop, …, or assigning the whole list).
// All functions run with the GIL held.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm::python {

// The array members of AgentModel, by Python attribute name.
struct MatrixField {
  const char* name;
  Matrix AgentModel::*member;
};
struct VectorField {
  const char* name;
  Vector AgentModel::*member;
};
inline constexpr MatrixField kMatrixFields[] = {{"A", &AgentModel::A},     {"B", &AgentModel::B},
                                                {"C", &AgentModel::C},     {"Q", &AgentModel::Q},
                                                {"R", &AgentModel::R},     {"Q_T", &AgentModel::Q_T},
                                                {"reference", &AgentModel::reference}};
inline constexpr VectorField kVectorFields[] = {{"x_min", &AgentModel::x_min}, {"x_max", &AgentModel::x_max},
                                                {"u_min", &AgentModel::u_min}, {"u_max", &AgentModel::u_max},
                                                {"x0", &AgentModel::x0}};

// A writable view of `member` of the agent wrapped by `self`; keeps `self` alive.
pybind11::array view_of(pybind11::object self, Matrix& member);
pybind11::array view_of(pybind11::object self, Vector& member);

// `member` = `value`, in place when the shape is the same; raises ValueError naming `field`
// when the shape changes while a view of `member` is alive.
void assign_array(Matrix& member, const Matrix& value, const std::string& field);
void assign_array(Vector& member, const Vector& value, const std::string& field);

// dst = src for an agent that may have live views (each array as assign_array).
void assign_agent(AgentModel& dst, const AgentModel& src);

// Raises RuntimeError when Python still holds one of `agents` (an agent object or an array
// view of it), which `operation` would move or destroy.
void ensure_unreferenced(const std::vector<AgentModel>& agents, const std::string& operation);

}  // namespace turboadmm::python
