// Scenario files: the JSON writer (format in include/turboadmm/io/scenario_file.hpp and
// docs/scenario-format.md): the long form of every field, version 2, infinite bounds as strings.
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "turboadmm/errors.hpp"
#include "turboadmm/io/scenario_file.hpp"

namespace turboadmm {

namespace {

constexpr int kWriteVersion = 2;  // the reader knows 1 and 2

using ordered_json = nlohmann::ordered_json;

ordered_json number_json(double x, const std::string& field) {
  if (std::isnan(x)) throw InvalidInputError(field, "NaN cannot be written to a scenario file");
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}

ordered_json vector_json(const Vector& v, const std::string& field) {
  ordered_json out = ordered_json::array();
  for (Eigen::Index k = 0; k < v.size(); ++k) out.push_back(number_json(v(k), field));
  return out;
}

ordered_json matrix_json(const Matrix& m, const std::string& field) {
  ordered_json out = ordered_json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) out.push_back(vector_json(m.row(r).transpose(), field));
  return out;
}

// dump() throws on invalid UTF-8; fail here, naming the field, rather than deep inside.
ordered_json string_json(const std::string& s, const std::string& field) {
  ordered_json out = s;
  try {
    (void)out.dump();
  } catch (const nlohmann::json::type_error&) {
    throw InvalidInputError(field, "not valid UTF-8, cannot be written as JSON");
  }
  return out;
}

ordered_json agent_json(const AgentModel& a, int k) {
  const std::string base = "agents[" + std::to_string(k) + "].";
  ordered_json out = ordered_json::object();
  out["name"] = string_json(a.name, base + "name");
  if (a.radius) out["radius"] = number_json(*a.radius, base + "radius");
  out["A"] = matrix_json(a.A, base + "A");
  out["B"] = matrix_json(a.B, base + "B");
  out["C"] = matrix_json(a.C, base + "C");
  out["Q"] = matrix_json(a.Q, base + "Q");
  out["R"] = matrix_json(a.R, base + "R");
  out["Q_T"] = matrix_json(a.Q_T, base + "Q_T");
  out["x_min"] = vector_json(a.x_min, base + "x_min");
  out["x_max"] = vector_json(a.x_max, base + "x_max");
  out["u_min"] = vector_json(a.u_min, base + "u_min");
  out["u_max"] = vector_json(a.u_max, base + "u_max");
  out["x0"] = vector_json(a.x0, base + "x0");
  out["reference"] = matrix_json(a.reference.transpose(), base + "reference");  // one row per r_t
  return out;
}

ordered_json obstacle_shape_json(const Obstacle& o, const std::string& base) {
  switch (o.shape) {
    case ObstacleShape::Sphere:
      return {{"center", vector_json(o.center, base + "center")}, {"radius", number_json(o.radius, base + "radius")}};
    case ObstacleShape::Box:
      return {{"lower", vector_json(o.lower, base + "lower")}, {"upper", vector_json(o.upper, base + "upper")}};
    case ObstacleShape::Polytope:
      return {{"normals", matrix_json(o.normals, base + "normals")}, {"offsets", vector_json(o.offsets, base + "offsets")}};
  }
  throw InvalidInputError(base + "shape", "unknown shape");
}

// {"name": …, "sphere" | "box" | "polytope": {…}}: the reader's long forms (a polygon was read
// as its polytope).
ordered_json obstacle_json(const Obstacle& o, int k) {
  const std::string base = "obstacles[" + std::to_string(k) + "].";
  ordered_json out = ordered_json::object();
  if (!o.name.empty()) out["name"] = string_json(o.name, base + "name");
  out[to_string(o.shape)] = obstacle_shape_json(o, base);
  return out;
}

bool is_scalar_array(const ordered_json& v) {
  for (const auto& e : v)
    if (e.is_structured()) return false;
  return true;
}

// Like dump(2), but arrays of scalars (vectors, matrix rows) stay on one line so that a
// matrix reads as rows and error lines point at a row. Scalars use nlohmann's dump,
// whose doubles round-trip exactly.
void pretty(const ordered_json& v, int indent, std::string& out) {
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  if (v.is_object() && !v.empty()) {
    out += "{\n";
    bool first = true;
    for (const auto& item : v.items()) {
      out += (first ? "" : ",\n") + pad + ordered_json(item.key()).dump() + ": ";
      pretty(item.value(), indent + 2, out);
      first = false;
    }
    out += "\n" + std::string(static_cast<std::size_t>(indent), ' ') + "}";
  } else if (v.is_array() && !v.empty() && !is_scalar_array(v)) {
    out += "[\n";
    for (std::size_t k = 0; k < v.size(); ++k) {
      out += (k == 0 ? "" : ",\n") + pad;
      pretty(v[k], indent + 2, out);
    }
    out += "\n" + std::string(static_cast<std::size_t>(indent), ' ') + "]";
  } else if (v.is_array()) {
    out += "[";
    for (std::size_t k = 0; k < v.size(); ++k) out += (k == 0 ? "" : ", ") + v[k].dump();
    out += "]";
  } else {
    out += v.dump();
  }
}

}  // namespace

std::string write_scenario_json(const Problem& problem, const std::string& name) {
  ordered_json root = ordered_json::object();
  root["format"] = kScenarioFormat;
  root["version"] = kWriteVersion;
  if (!name.empty()) root["name"] = string_json(name, "name");
  root["horizon"] = problem.horizon;
  root["d_safe"] = number_json(problem.d_safe, "d_safe");
  if (problem.pairs == all_pairs(problem.num_agents())) {
    root["pairs"] = "all";
  } else {
    ordered_json pairs = ordered_json::array();
    for (const AgentPair& p : problem.pairs) pairs.push_back(ordered_json::array({p.i, p.j}));
    root["pairs"] = std::move(pairs);
  }
  if (!problem.obstacles.empty()) {
    ordered_json obstacles = ordered_json::array();
    for (int k = 0; k < static_cast<int>(problem.obstacles.size()); ++k)
      obstacles.push_back(obstacle_json(problem.obstacles[k], k));
    root["obstacles"] = std::move(obstacles);
  }
  ordered_json agents = ordered_json::array();
  for (int k = 0; k < problem.num_agents(); ++k) agents.push_back(agent_json(problem.agents[k], k));
  root["agents"] = std::move(agents);

  std::string out;
  pretty(root, 0, out);
  out += "\n";
  return out;
}

void write_scenario_file(const Problem& problem, const std::string& path, const std::string& name) {
  const std::string text = write_scenario_json(problem, name);  // before truncating the file
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InvalidInputError("path", "cannot open \"" + path + "\" for writing");
  out << text;
  out.flush();
  if (!out) throw InvalidInputError("path", "cannot write \"" + path + "\"");
}

}  // namespace turboadmm
