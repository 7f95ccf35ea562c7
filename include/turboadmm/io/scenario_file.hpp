#pragma once
// Scenario files (JSON): reader and writer.

#include <cstdint>
#include <string>

#include "turboadmm/problem/problem.hpp"

namespace turboadmm {

// Scenario files. Format (see docs/scenario-format.md): {"format": "turboadmm-scenario",
// "version": 2, "horizon", "dt", "d_safe", "pairs": "all" | [[i, j], …], "agent_defaults": {…},
// "agents": [{"name", "radius", "dynamics" | "A", "B", "C", "Q", "R", "Q_T", boxes "x_min",
// "x_max", "u_min", "u_max" (optional) or "v_max", "a_max", "p_min", "p_max", "x0" | "start",
// "reference" | "goal" with "speed" or "arrival"}, …]}. Matrices are arrays of rows; "inf"/"-inf"
// strings stand for infinite bounds. Any agent field may come from "agent_defaults".
// "obstacles" (version 2): [{"name", "sphere": {"center", "radius"}} | {"box": {"lower",
// "upper"} or {"center", "size"}} | {"polytope": {"normals", "offsets"}} | {"polygon":
// {"vertices"}} (2-D, convex; read as its polytope)].
// Version 1 (no dt, radius, presets or shorthands; every field required) is still read as before.
// The writer writes version 2 in the long form (explicit matrices, plus "radius" when set,
// obstacles as sphere, box (lower, upper) and polytope; "obstacles" only when there are some).
// Readers throw ParseError naming the field and its line, never anything else.
// read_scenario_file reads regular files only (not /dev/zero, FIFOs or directories) of at
// most kMaxScenarioFileBytes: crossing-1000 is 3 MB, so 64 MiB leaves room for large
// heterogeneous scenarios while bounding the reader's memory (at worst about 25× the
// file, for a file of bare numbers: nlohmann keeps 16 bytes and more per value).
constexpr std::uintmax_t kMaxScenarioFileBytes = 64u << 20;
// The "format" value of every scenario file.
constexpr const char* kScenarioFormat = "turboadmm-scenario";
Problem read_scenario_json(const std::string& text, const std::string& source_name = "");
Problem read_scenario_file(const std::string& path);
std::string write_scenario_json(const Problem& problem, const std::string& name = "");
void write_scenario_file(const Problem& problem, const std::string& path,
                         const std::string& name = "");

}  // namespace turboadmm
