#pragma once
// Pieces of the turboadmm._core module, one per source file.

#include <pybind11/pybind11.h>

#include <vector>

#include "turboadmm/problem/problem.hpp"
#include "turboadmm/sqp/observer.hpp"

// problem.agents is bound as an opaque list so that problem.agents[0].Q[0, 0] = 2 edits the
// problem itself, not a converted copy.
PYBIND11_MAKE_OPAQUE(std::vector<turboadmm::AgentModel>)

namespace turboadmm::python {

void bind_errors(pybind11::module_& m);
void bind_problem(pybind11::module_& m);
void bind_obstacles(pybind11::module_& m);          // Obstacle, ObstacleShape
void bind_obstacle_measures(pybind11::module_& m);  // after Trajectory: min_obstacle_clearance, …
void bind_solver(pybind11::module_& m);
void bind_mpc(pybind11::module_& m);

}  // namespace turboadmm::python

namespace turboadmm::python {

// An __init__ that takes keyword arguments only and assigns each to the attribute of that
// name, so that every settings struct reads Settings(rho=2.0, threads=2) with the C++
// defaults for the rest; unknown names raise AttributeError, wrong types TypeError.
template <class T>
auto init_from_keywords() {
  return pybind11::init([](const pybind11::kwargs& keywords) {
    auto value = std::make_unique<T>();
    pybind11::object view = pybind11::cast(value.get(), pybind11::return_value_policy::reference);
    for (const auto& [key, item] : keywords) {
      if (!pybind11::hasattr(view, key))
        throw pybind11::attribute_error("unknown setting '" + pybind11::str(key).cast<std::string>() + "'");
      view.attr(key) = item;
    }
    return value;
  });
}

// What a Python observer returned: None or ObserverAction.Continue go on, ObserverAction.Stop
// stops; anything else is a TypeError (True would read as either).
inline ObserverAction observer_action(const pybind11::object& answer) {
  if (answer.is_none()) return ObserverAction::Continue;
  if (pybind11::isinstance<ObserverAction>(answer)) return answer.cast<ObserverAction>();
  throw pybind11::type_error("an observer returns None or ObserverAction, not " +
                             pybind11::repr(answer.get_type()).cast<std::string>());
}

}  // namespace turboadmm::python
