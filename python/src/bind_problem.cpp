// Agents, problems, trajectories, their quality measures and scenarios (files, crossing, families).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <limits>
#include <optional>

#include "agent_views.hpp"
#include "bindings.hpp"
#include "turboadmm/io/scenario_file.hpp"
#include "turboadmm/scenarios/crossing.hpp"
#include "turboadmm/scenarios/families.hpp"
#include "turboadmm/problem/parameters.hpp"
#include "turboadmm/problem/trajectory.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace turboadmm::python {
namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

// Omitted boxes are unbounded: sized from A (n) and B (m).
Vector or_constant(const Vector& v, Eigen::Index size, double value) {
  return v.size() == 0 ? Vector::Constant(size, value) : v;
}

AgentModel make_agent(std::string name, Matrix A, Matrix B, Matrix C, Matrix Q, Matrix R, Matrix Q_T,
                      Vector x0, Matrix reference, Vector x_min, Vector x_max, Vector u_min, Vector u_max,
                      std::optional<double> radius) {
  AgentModel a;
  a.name = std::move(name);
  a.radius = radius;
  a.x_min = or_constant(x_min, A.rows(), -inf);
  a.x_max = or_constant(x_max, A.rows(), inf);
  a.u_min = or_constant(u_min, B.cols(), -inf);
  a.u_max = or_constant(u_max, B.cols(), inf);
  a.A = std::move(A);
  a.B = std::move(B);
  a.C = std::move(C);
  a.Q = std::move(Q);
  a.R = std::move(R);
  a.Q_T = std::move(Q_T);
  a.x0 = std::move(x0);
  a.reference = std::move(reference);
  return a;
}

std::vector<std::pair<int, int>> pairs_of(const Problem& p) {
  std::vector<std::pair<int, int>> out;
  for (const AgentPair& e : p.pairs) out.emplace_back(e.i, e.j);
  return out;
}

void set_pairs(Problem& p, const std::vector<std::pair<int, int>>& pairs) {
  p.pairs.clear();
  for (const auto& [i, j] : pairs) p.pairs.push_back({i, j});
}

Problem make_problem(std::vector<AgentModel> agents, int horizon, double d_safe,
                     const std::optional<std::vector<std::pair<int, int>>>& pairs, std::vector<Obstacle> obstacles) {
  Problem p;
  p.agents = std::move(agents);
  p.horizon = horizon;
  p.d_safe = d_safe;
  p.obstacles = std::move(obstacles);
  if (pairs) set_pairs(p, *pairs);
  else p.pairs = all_pairs(p.num_agents());
  return p;
}

// An array attribute whose getter is a writable numpy view into the agent (def_readwrite
// would give a read-only one) and whose setter copies (in place when the shape is kept);
// agent_views.hpp keeps the views from outliving their storage.
template <class T>
void array_attribute(py::class_<AgentModel>& cls, const char* name, T AgentModel::*member) {
  cls.def_property(
      name, [member](py::object self) { return view_of(self, self.cast<AgentModel&>().*member); },
      [member, name](AgentModel& a, const T& value) { assign_array(a.*member, value, name); });
}

// problem.agents: std::vector's interface, but refusing to move or destroy agents Python
// still holds (ensure_unreferenced), and assigning elements shape-safely (assign_agent).
template <class ListClass>
void guard_agent_list(ListClass& list) {
  using Agents = std::vector<AgentModel>;
  for (const char* name : {"append", "extend", "insert", "pop", "clear", "__delitem__", "__setitem__"})
    py::delattr(list, name);
  auto index = [](const Agents& v, py::ssize_t i) {
    if (i < 0) i += static_cast<py::ssize_t>(v.size());
    if (i < 0 || i >= static_cast<py::ssize_t>(v.size())) throw py::index_error("agent index out of range");
    return static_cast<std::size_t>(i);
  };
  list.def("append", [](Agents& v, const AgentModel& a) {
        ensure_unreferenced(v, "append");
        v.push_back(a);
      }, "agent"_a)
      .def("extend", [](Agents& v, const std::vector<AgentModel>& more) {
        ensure_unreferenced(v, "extend");
        v.insert(v.end(), more.begin(), more.end());
      }, "agents"_a)
      .def("insert", [index](Agents& v, py::ssize_t i, const AgentModel& a) {
        ensure_unreferenced(v, "insert");
        const std::size_t at = i >= static_cast<py::ssize_t>(v.size()) ? v.size() : index(v, i);
        v.insert(v.begin() + static_cast<std::ptrdiff_t>(at), a);
      }, "index"_a, "agent"_a)
      .def("pop", [index](Agents& v, py::ssize_t i) {
        const std::size_t at = index(v, i);
        ensure_unreferenced(v, "pop");
        AgentModel out = v[at];
        v.erase(v.begin() + static_cast<std::ptrdiff_t>(at));
        return out;
      }, "index"_a = -1)
      .def("clear", [](Agents& v) {
        ensure_unreferenced(v, "clear");
        v.clear();
      })
      .def("__delitem__", [index](Agents& v, py::ssize_t i) {
        const std::size_t at = index(v, i);
        ensure_unreferenced(v, "__delitem__");
        v.erase(v.begin() + static_cast<std::ptrdiff_t>(at));
      })
      .def("__setitem__", [index](Agents& v, py::ssize_t i, const AgentModel& a) { assign_agent(v[index(v, i)], a); });
}

void bind_agent(py::module_& m) {
  py::class_<AgentModel> agent(m, "AgentModel",
                         "One agent: linear dynamics x+ = A x + B u, positions C x, weights Q, R, Q_T, "
                         "boxes, start x0 and reference (n × (T+1)). Arrays are read and written as numpy "
                         "arrays; the attribute returns a view into the agent.");
  agent.def(py::init(&make_agent), py::kw_only(), "name"_a = "", "A"_a = Matrix(), "B"_a = Matrix(),
           "C"_a = Matrix(), "Q"_a = Matrix(), "R"_a = Matrix(), "Q_T"_a = Matrix(), "x0"_a = Vector(),
           "reference"_a = Matrix(), "x_min"_a = Vector(), "x_max"_a = Vector(), "u_min"_a = Vector(),
           "u_max"_a = Vector(), "radius"_a = py::none(),
           "Omitted boxes (x_min, …) are unbounded; radius None: d_safe / 2.")
      .def_readwrite("name", &AgentModel::name)
      .def_readwrite("radius", &AgentModel::radius, "m, or None (the problem's d_safe / 2).");
  for (const auto& f : kMatrixFields) array_attribute(agent, f.name, f.member);
  for (const auto& f : kVectorFields) array_attribute(agent, f.name, f.member);
  agent
      .def_property_readonly("state_dim", &AgentModel::state_dim)
      .def_property_readonly("input_dim", &AgentModel::input_dim)
      .def_property_readonly("position_dim", &AgentModel::position_dim)
      .def("__repr__", [](const AgentModel& a) {
        return "AgentModel(name='" + a.name + "', n=" + std::to_string(a.state_dim()) +
               ", m=" + std::to_string(a.input_dim()) + ")";
      });
  auto list = py::bind_vector<std::vector<AgentModel>>(
      m, "AgentList",
      "The agents of a problem, edited in place. Changing its length while an agent taken from it "
      "(or a numpy view of one) is still held raises RuntimeError instead of leaving it dangling.");
  guard_agent_list(list);
  py::implicitly_convertible<py::list, std::vector<AgentModel>>();
  py::implicitly_convertible<py::tuple, std::vector<AgentModel>>();
}

void bind_problem_class(py::module_& m) {
  py::class_<Problem>(m, "Problem",
                      "Agents, horizon T, safety distance d_safe and the collision pairs (i < j).")
      .def(py::init(&make_problem), "agents"_a, "horizon"_a, "d_safe"_a, "pairs"_a = py::none(),
           "obstacles"_a = std::vector<Obstacle>{}, "pairs=None means every pair of agents.")
      .def_property(
          "agents", [](Problem& p) -> std::vector<AgentModel>& { return p.agents; },
          [](Problem& p, const std::vector<AgentModel>& agents) {
            ensure_unreferenced(p.agents, "assign");
            p.agents = agents;
          },
          py::return_value_policy::reference_internal)
      .def_readwrite("horizon", &Problem::horizon)
      .def_readwrite("d_safe", &Problem::d_safe)
      .def_property("pairs", &pairs_of, &set_pairs, "Collision pairs as (i, j) tuples (a copy: assign to change).")
      .def_property(
          "obstacles", [](const Problem& p) { return p.obstacles; },
          [](Problem& p, std::vector<Obstacle> obstacles) { p.obstacles = std::move(obstacles); },
          "Static obstacles, a list of Obstacle (a copy: assign to change).")
      .def_property_readonly("num_agents", &Problem::num_agents)
      .def_property_readonly("position_dim", &Problem::position_dim)
      .def("radius", &Problem::radius, "i"_a, "Agent i's radius (d_safe / 2 when it has none).")
      .def("pair_distance", py::overload_cast<int, int>(&Problem::pair_distance, py::const_), "i"_a, "j"_a,
           "The distance the pair keeps: radius(i) + radius(j).")
      .def("has_radii", &Problem::has_radii)
      .def("max_pair_distance", &Problem::max_pair_distance)
      .def("__repr__", [](const Problem& p) {
        return "Problem(" + std::to_string(p.num_agents()) + " agents, horizon=" + std::to_string(p.horizon) +
               ", d_safe=" + py::repr(py::float_(p.d_safe)).cast<std::string>() + ", " +
               std::to_string(p.pairs.size()) + " pairs" +
               (p.obstacles.empty() ? "" : ", " + std::to_string(p.obstacles.size()) + " obstacles") + ")";
      });
  m.def("validate", [](const Problem& p) { validate(p); }, "problem"_a,
        "Raises InvalidInputError naming the agent and field of the first problem found.");
  m.def("all_pairs", [](int n) {
    Problem p;
    p.pairs = all_pairs(n);
    return pairs_of(p);
  }, "num_agents"_a, "Every (i, j) with 0 <= i < j < num_agents.");
}

void bind_trajectory(py::module_& m) {
  py::class_<Trajectory>(m, "Trajectory", "Per agent: states n × (T+1) (column 0 is x0) and inputs m × T.")
      .def(py::init([](std::vector<Matrix> states, std::vector<Matrix> inputs) {
             return Trajectory{std::move(states), std::move(inputs)};
           }),
           "states"_a, "inputs"_a)
      .def_readwrite("states", &Trajectory::states, "List of n × (T+1) arrays (a copy: assign to change).")
      .def_readwrite("inputs", &Trajectory::inputs, "List of m × T arrays (a copy: assign to change).")
      .def("__len__", [](const Trajectory& t) { return t.states.size(); });

  py::class_<Separation>(m, "Separation",
                         "The pair (agent_i, agent_j) and step with the least clearance: its distance, the "
                         "distance it must keep (required) and clearance = distance - required.")
      .def_readonly("distance", &Separation::distance)
      .def_readonly("required", &Separation::required)
      .def_property_readonly("clearance", &Separation::clearance)
      .def_readonly("agent_i", &Separation::agent_i)
      .def_readonly("agent_j", &Separation::agent_j)
      .def_readonly("step", &Separation::step)
      .def("__repr__", [](const Separation& s) {
        return "Separation(distance=" + py::repr(py::float_(s.distance)).cast<std::string>() + ", agents=(" +
               std::to_string(s.agent_i) + ", " + std::to_string(s.agent_j) + "), step=" +
               std::to_string(s.step) + ")";
      });

  m.def("reference_trajectory", &reference_trajectory, "problem"_a);
  m.def("rollout", &rollout, "problem"_a, "inputs"_a, "States simulated from x0 with the given inputs.");
  m.def("shift_trajectory", &shift_trajectory, "problem"_a, "trajectory"_a,
        "The receding-horizon shift: states and inputs one step earlier, the last input held and the last state "
        "by the dynamics (the next control step's initial guess).");
  m.def("objective", &objective, "problem"_a, "trajectory"_a);
  m.def("dynamics_residual", &dynamics_residual, "problem"_a, "trajectory"_a);
  m.def("bound_violation", &bound_violation, "problem"_a, "trajectory"_a);
  m.def("min_separation", &min_separation, "problem"_a, "trajectory"_a);
  m.def("mean_terminal_error", &mean_terminal_error, "problem"_a, "trajectory"_a);
}

void bind_families(py::module_& m) {
  py::enum_<ScenarioFamily>(m, "ScenarioFamily", "Generated scenario families (families.hpp); str() gives the CLI name.")
      .value("Crossing", ScenarioFamily::Crossing)
      .value("Swap", ScenarioFamily::Swap)
      .value("Corridor", ScenarioFamily::Corridor)
      .value("Grid", ScenarioFamily::Grid)
      .value("Random3d", ScenarioFamily::Random3d)
      .value("Hetero", ScenarioFamily::Hetero)
      .value("Swaps", ScenarioFamily::Swaps)
      .value("Swaps3d", ScenarioFamily::Swaps3d)
      .value("Warehouse", ScenarioFamily::Warehouse)
      .def("__str__", [](ScenarioFamily f) { return std::string(to_string(f)); });
  py::class_<FamilyOptions>(m, "FamilyOptions", "Settings of the scenario families (keyword arguments).")
      .def(init_from_keywords<FamilyOptions>())
      .def_readwrite("horizon", &FamilyOptions::horizon)
      .def_readwrite("dt", &FamilyOptions::dt)
      .def_readwrite("d_safe", &FamilyOptions::d_safe)
      .def_readwrite("density", &FamilyOptions::density)
      .def_readwrite("min_start_spacing", &FamilyOptions::min_start_spacing)
      .def("validate", &FamilyOptions::validate, "Raises InvalidInputError naming the field.");
  m.def("make_scenario", &make_scenario, "family"_a, "num_agents"_a, "seed"_a = 0, "options"_a = FamilyOptions{},
        "A generated scenario, feasible by construction (all agents at rest is a witness).");
  m.def("make_scenario",
        [](const std::string& family, int num_agents, std::uint64_t seed, const FamilyOptions& options) {
          return make_scenario(scenario_family_from_string(family), num_agents, seed, options);
        },
        "family"_a, "num_agents"_a, "seed"_a = 0, "options"_a = FamilyOptions{},
        "The family by its CLI name (crossing, swap, corridor, grid, random3d, hetero, swaps, swaps3d, warehouse).");
  m.def("scenario_family_names", &scenario_family_names, "The CLI names of the families.");
  m.def("rest_trajectory", &rest_trajectory, "problem"_a, "Every agent at x0 with zero input for the whole horizon.");
  m.def("rest_witness_failure", &rest_witness_failure, "problem"_a,
        "Empty when the rest trajectory is feasible (a certificate); otherwise what fails.");
}

void bind_scenarios(py::module_& m) {
  py::class_<CrossingOptions>(m, "CrossingOptions", "Settings of the crossing scenario (keyword arguments).")
      .def(init_from_keywords<CrossingOptions>())
      .def_readwrite("horizon", &CrossingOptions::horizon)
      .def_readwrite("dt", &CrossingOptions::dt)
      .def_readwrite("d_safe", &CrossingOptions::d_safe)
      .def_readwrite("circle_radius", &CrossingOptions::circle_radius)
      .def_readwrite("perturbation", &CrossingOptions::perturbation)
      .def_readwrite("position_bound", &CrossingOptions::position_bound)
      .def_readwrite("velocity_bound", &CrossingOptions::velocity_bound)
      .def_readwrite("acceleration_bound", &CrossingOptions::acceleration_bound)
      .def_readwrite("position_weight", &CrossingOptions::position_weight)
      .def_readwrite("velocity_weight", &CrossingOptions::velocity_weight)
      .def_readwrite("terminal_factor", &CrossingOptions::terminal_factor)
      .def_readwrite("input_weight", &CrossingOptions::input_weight);
  m.def("make_crossing", &make_crossing, "num_agents"_a, "seed"_a = 0, "options"_a = CrossingOptions{},
        "The crossing benchmark: agents on a circle, goals antipodal (2D double integrators).");
  bind_families(m);
  m.def("read_scenario_json", &read_scenario_json, "text"_a, "source_name"_a = "");
  m.def("read_scenario_file", &read_scenario_file, "path"_a);
  m.def("write_scenario_json", &write_scenario_json, "problem"_a, "name"_a = "");
  m.def("write_scenario_file", &write_scenario_file, "problem"_a, "path"_a, "name"_a = "");
}

}  // namespace

void bind_problem(py::module_& m) {
  bind_agent(m);
  bind_obstacles(m);
  bind_problem_class(m);
  bind_trajectory(m);
  bind_obstacle_measures(m);
  bind_scenarios(m);
}

}  // namespace turboadmm::python
