// Scenario files: JSON reader and writer (format in include/turboadmm/io/scenario_file.hpp).
#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "io/json_locator.hpp"
#include "scenarios/agent_models.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/io/scenario_file.hpp"

namespace turboadmm {

namespace {

using json = nlohmann::json;
using detail::JsonLocator;

// Matrix and vector entries of all agents together (agent_defaults counted once per agent
// that takes them): 128 MB of doubles. "{}" is an agent of 3 bytes that copies the
// defaults, so the file size alone does not bound the memory.
constexpr double kMaxTotalEntries = 1 << 24;

const std::array<const char*, 8> kTopLevelKeys = {
    "format", "version", "name", "horizon", "d_safe", "pairs", "agent_defaults", "agents"};
const std::array<const char*, 2> kTopLevelV2Keys = {"dt", "obstacles"};
const std::array<const char*, 13> kAgentKeys = {
    "name", "A", "B", "C", "Q", "R", "Q_T", "x_min", "x_max", "u_min", "u_max", "x0", "reference"};
// Keys of version 2 only: a version-1 file naming one is told so.
const std::array<const char*, 10> kAgentV2Keys = {
    "radius", "dynamics", "start", "goal", "speed", "arrival", "v_max", "a_max", "p_min", "p_max"};

template <std::size_t N>
bool is_one_of(const std::string& key, const std::array<const char*, N>& keys) {
  for (const char* k : keys)
    if (key == k) return true;
  return false;
}

template <std::size_t N>
std::string list_of(const std::array<const char*, N>& keys) {
  std::string out;
  for (const char* k : keys) out += (out.empty() ? "" : ", ") + std::string(k);
  return out;
}

std::string index_path(const std::string& base, std::size_t k) {
  return base + "[" + std::to_string(k) + "]";
}

std::string key_path(const std::string& base, const std::string& key) {
  return base.empty() ? key : base + "." + key;
}

// "agents[3].Q[1]" -> "agents[3].Q" -> "agents[3]" -> "agents" -> "".
std::string parent_path(const std::string& path) {
  const std::size_t cut = path.find_last_of(".[");
  return cut == std::string::npos ? std::string() : path.substr(0, cut);
}

// 1-based line of a byte offset: newlines strictly before it, plus one.
int line_at(const std::string& text, std::size_t offset) {
  if (offset > text.size()) offset = text.size();
  int line = 1;
  for (std::size_t k = 0; k < offset; ++k)
    if (text[k] == '\n') ++line;
  return line;
}

// nlohmann's what() starts with "[json.exception.parse_error.101] "; the rest is the message.
std::string without_exception_tag(const std::string& what) {
  if (what.empty() || what[0] != '[') return what;
  const std::size_t close = what.find("] ");
  return close == std::string::npos ? what : what.substr(close + 2);
}

double entry_count(const AgentModel& a) {
  const Eigen::Index matrices = a.A.size() + a.B.size() + a.C.size() + a.Q.size() + a.R.size() + a.Q_T.size() +
                                a.reference.size();
  const Eigen::Index vectors = a.x_min.size() + a.x_max.size() + a.u_min.size() + a.u_max.size() + a.x0.size();
  return static_cast<double>(matrices + vectors);
}

// A key of a million characters must not make a message of a million characters. Cut at
// a UTF-8 character boundary, so that the message stays valid UTF-8 (Python decodes it).
std::string shortened(const std::string& text, std::size_t limit = 120) {
  if (text.size() <= limit) return text;
  std::size_t cut = limit;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return text.substr(0, cut) + "...";
}

// nlohmann's messages quote the bytes it read, which may end inside a UTF-8 character (an
// unexpected 'é' is reported after its first byte): such bytes become '?', so that every
// message is valid UTF-8 (Python decodes it strictly).
std::string valid_utf8(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t k = 0; k < text.size();) {
    const auto c = static_cast<unsigned char>(text[k]);
    const std::size_t length = c < 0x80 ? 1 : c < 0xC2 ? 0 : c < 0xE0 ? 2 : c < 0xF0 ? 3 : c < 0xF5 ? 4 : 0;
    bool ok = length > 0 && k + length <= text.size();
    for (std::size_t j = 1; ok && j < length; ++j) ok = (static_cast<unsigned char>(text[k + j]) & 0xC0) == 0x80;
    if (ok) {
      out.append(text, k, length);
      k += length;
    } else {
      out += '?';
      ++k;
    }
  }
  return out;
}

// A value in a message: scalars as JSON, containers by their type (dumping a deeply nested
// container would recurse, and a long one would flood the message).
std::string describe(const json& v) {
  if (v.is_structured()) return std::string("a JSON ") + v.type_name();
  return shortened(v.dump(-1, ' ', false, json::error_handler_t::replace));
}

// nlohmann's DOM builder, except that a parse error becomes a ParseError with the line and
// the path of the value being read. json::parse alone throws out_of_range.406 for "1e400"
// with no position, and parse_error.101 with only a byte offset: the parser hands the
// position to the SAX handler, so we take it there. The path costs a counter per value;
// its string is built only on error. (json_sax_dom_parser is nlohmann's own DOM builder.)
class LocatingDomBuilder {
 public:
  LocatingDomBuilder(json& root, const std::string& text, const std::string& source)
      : dom_(root), text_(text), source_(source) {}

  bool null() { return value(), dom_.null(); }
  bool boolean(bool v) { return value(), dom_.boolean(v); }
  bool number_integer(json::number_integer_t v) { return value(), dom_.number_integer(v); }
  bool number_unsigned(json::number_unsigned_t v) { return value(), dom_.number_unsigned(v); }
  bool number_float(json::number_float_t v, const json::string_t& s) { return value(), dom_.number_float(v, s); }
  bool string(json::string_t& v) { return value(), dom_.string(v); }
  bool binary(json::binary_t& v) { return value(), dom_.binary(v); }
  bool start_object(std::size_t n) { return open(false), dom_.start_object(n); }
  bool key(json::string_t& v) { return frames_.back().key = v, dom_.key(v); }
  bool end_object() { return frames_.pop_back(), dom_.end_object(); }
  bool start_array(std::size_t n) { return open(true), dom_.start_array(n); }
  bool end_array() { return frames_.pop_back(), dom_.end_array(); }

  template <class Exception>
  [[noreturn]] bool parse_error(std::size_t chars_read, const std::string& /*token*/, const Exception& e) {
    // chars_read counts the last character read; the line is the one holding it.
    const std::size_t offset = chars_read == 0 ? 0 : chars_read - 1;
    throw ParseError(source_, line_at(text_, offset), shortened(path()),
                     shortened(valid_utf8(without_exception_tag(e.what())), 300));
  }

 private:
  struct Frame {
    bool is_array = false;
    std::size_t started = 0;  // arrays: elements begun so far
    std::string key;          // objects: the current member's key
  };

  void value() {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().started;
  }
  void open(bool is_array) {
    value();
    frames_.push_back({is_array, 0, {}});
  }
  // Path of the value being read when the error came: the open element of each array
  // (the next one in the innermost), the current key of each object.
  std::string path() const {
    std::string out;
    for (std::size_t d = 0; d < frames_.size(); ++d) {
      const Frame& f = frames_[d];
      if (f.is_array) {
        const std::size_t k = d + 1 == frames_.size() ? f.started : f.started - 1;
        out = index_path(out, k);
      } else if (!f.key.empty()) {  // empty before an object's first key
        out = key_path(out, f.key);
      }
    }
    return out;
  }

  nlohmann::detail::json_sax_dom_parser<json> dom_;
  const std::string& text_;
  const std::string& source_;
  std::vector<Frame> frames_;
};

json parse_json(const std::string& text, const std::string& source) {
  json root;
  LocatingDomBuilder builder(root, text, source);
  json::sax_parse(text, &builder);
  return root;
}

// Turns the parsed JSON into a Problem; every error names a path and its line.
class ScenarioReader {
 public:
  ScenarioReader(const std::string& source, const JsonLocator& locator)
      : source_(source), locator_(locator) {}

  Problem read(const json& root);
  [[noreturn]] void fail(const std::string& path, const std::string& message) const {
    throw ParseError(source_, line_for(path), shortened(path), message);
  }
  // Line of the longest prefix of `path` that exists in the text. Agent fields taken
  // from agent_defaults point at the default, where the user has to fix it; fields set by a
  // version-2 shorthand point at the shorthand.
  int line_for(const std::string& path) const;
  void alias(const std::string& derived, const std::string& written) { aliases_[derived] = written; }
  // A validation field that is not the file's own path (an obstacle's "obstacles[k].center"
  // is written "obstacles[k].sphere.center"): errors name the file's path.
  void rename(const std::string& field, const std::string& written) {
    alias(field, written);
    renames_[field] = written;
  }
  std::string written_field(const std::string& field) const {
    const auto it = renames_.find(field);
    return it == renames_.end() ? field : it->second;
  }

  const json& member(const json& object, const std::string& path, const std::string& key) const;
  // Unknown keys are errors; keys of version 2 in a version-1 file say so.
  template <std::size_t N, std::size_t M>
  void check_keys(const json& object, const std::string& path, const std::array<const char*, N>& v1_keys,
                  const std::array<const char*, M>& v2_keys) const;

  int integer(const json& v, const std::string& path) const;
  double number(const json& v, const std::string& path) const;
  std::string string(const json& v, const std::string& path) const;
  Vector vector(const json& v, const std::string& path) const;
  Matrix matrix(const json& v, const std::string& path) const;
  std::vector<AgentPair> pairs(const json& v, const std::string& path, int num_agents) const;
  // The agents array, checked for its type and kMaxAgents.
  const json& agent_list(const json& root) const;
  void count_entries(double& entries, double more, std::size_t k) const;
  double positive(const json& v, const std::string& path, const std::string& unit) const;
  double d_safe_from_radii(const Problem& problem) const;

 private:
  Problem read_v1(const json& root);
  Problem read_v2(const json& root);

  void read_agent_field(const std::string& key, const json& v, const std::string& path,
                        AgentModel& agent) const;
  std::set<std::string> read_agent_fields(const json& object, const std::string& path,
                                          AgentModel& agent) const;
  AgentModel read_agent(const json& object, std::size_t k, const AgentModel& defaults,
                        const std::set<std::string>& defaulted);

  const std::string& source_;
  const JsonLocator& locator_;
  int version_ = 1;
  std::map<std::string, std::string> aliases_;  // "agents[k].F" -> "agent_defaults.F"
  std::map<std::string, std::string> renames_;  // "obstacles[k].F" -> "obstacles[k].shape.F"
};

int ScenarioReader::line_for(const std::string& path) const {
  // Each step is a scan of the text; paths built by this reader are a few levels deep, so
  // the cap only guards against a pathological key full of '.' and '['.
  constexpr int kMaxSteps = 16;
  std::string p = path;
  for (int step = 0; step < kMaxSteps; ++step, p = parent_path(p)) {
    if (const int line = locator_.line_of(p); line > 0) return line;
    const auto alias = aliases_.find(p);
    if (alias != aliases_.end()) return line_for(alias->second + path.substr(p.size()));
    if (p.empty()) return 0;
  }
  return 0;
}

const json& ScenarioReader::member(const json& object, const std::string& path,
                                   const std::string& key) const {
  const auto it = object.find(key);
  if (it == object.end()) fail(key_path(path, key), "missing required field \"" + key + "\"");
  return *it;
}

template <std::size_t N, std::size_t M>
void ScenarioReader::check_keys(const json& object, const std::string& path,
                                const std::array<const char*, N>& v1_keys,
                                const std::array<const char*, M>& v2_keys) const {
  for (const auto& item : object.items()) {
    const std::string& key = item.key();
    if (is_one_of(key, v1_keys) || (version_ >= 2 && is_one_of(key, v2_keys))) continue;
    if (is_one_of(key, v2_keys))
      fail(key_path(path, key), "\"" + key + "\" needs \"version\": 2 (this file is version 1)");
    fail(key_path(path, key), "unknown key \"" + shortened(key) + "\" (allowed: " + list_of(v1_keys) +
                                  (version_ >= 2 && M > 0 ? ", " + list_of(v2_keys) : std::string()) + ")");
  }
}

int ScenarioReader::integer(const json& v, const std::string& path) const {
  constexpr auto kMax = static_cast<std::int64_t>(std::numeric_limits<int>::max());
  constexpr auto kMin = static_cast<std::int64_t>(std::numeric_limits<int>::min());
  if (v.is_number_unsigned()) {
    if (v.get<std::uint64_t>() > static_cast<std::uint64_t>(kMax)) fail(path, "integer out of range");
    return static_cast<int>(v.get<std::uint64_t>());
  }
  if (v.is_number_integer()) {
    const auto s = v.get<std::int64_t>();
    if (s < kMin || s > kMax) fail(path, "integer out of range");
    return static_cast<int>(s);
  }
  // JSON integers beyond 64 bits arrive as doubles (nlohmann's fallback).
  if (v.is_number_float() && std::abs(v.get<double>()) >= 0x1p63)
    fail(path, "integer out of range (" + describe(v) + ")");
  fail(path, std::string("expected an integer, got ") +
                 (v.is_number_float() ? "a non-integer number" : v.type_name()));
}

double ScenarioReader::number(const json& v, const std::string& path) const {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    // JSON has no infinity literal; unbounded boxes are written as strings.
    const auto& s = v.get_ref<const std::string&>();
    if (s == "inf" || s == "+inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    fail(path, "expected a number, \"inf\" or \"-inf\", got the string \"" + shortened(s) + "\"");
  }
  fail(path, std::string("expected a number, got ") + v.type_name());
}

std::string ScenarioReader::string(const json& v, const std::string& path) const {
  if (!v.is_string()) fail(path, std::string("expected a string, got ") + v.type_name());
  return v.get<std::string>();
}

Vector ScenarioReader::vector(const json& v, const std::string& path) const {
  if (!v.is_array()) fail(path, std::string("expected an array of numbers, got ") + v.type_name());
  Vector out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k)
    out(static_cast<Eigen::Index>(k)) = number(v[k], index_path(path, k));
  return out;
}

Matrix ScenarioReader::matrix(const json& v, const std::string& path) const {
  if (!v.is_array())
    fail(path, std::string("expected a matrix (array of rows), got ") + v.type_name());
  const std::size_t rows = v.size();
  const std::size_t cols = rows == 0 || !v[0].is_array() ? 0 : v[0].size();
  Matrix out(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t r = 0; r < rows; ++r) {
    const std::string row_path = index_path(path, r);
    if (!v[r].is_array())
      fail(row_path, std::string("expected a matrix row (array of numbers), got ") + v[r].type_name());
    if (v[r].size() != cols)
      fail(row_path, "ragged matrix: row " + std::to_string(r) + " has " +
                         std::to_string(v[r].size()) + " entries, row 0 has " + std::to_string(cols));
    for (std::size_t c = 0; c < cols; ++c)
      out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
          number(v[r][c], index_path(row_path, c));
  }
  return out;
}

std::vector<AgentPair> ScenarioReader::pairs(const json& v, const std::string& path,
                                             int num_agents) const {
  if (v.is_string()) {
    if (v.get_ref<const std::string&>() != "all")
      fail(path, "expected \"all\" or a list of [i, j] pairs, got the string \"" +
                     shortened(v.get<std::string>()) + "\"");
    return all_pairs(num_agents);
  }
  if (!v.is_array())
    fail(path, std::string("expected \"all\" or a list of [i, j] pairs, got ") + v.type_name());
  std::vector<AgentPair> out;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const std::string pair_path = index_path(path, k);
    if (!v[k].is_array() || v[k].size() != 2) fail(pair_path, "expected a pair [i, j] of agent indices");
    out.push_back({integer(v[k][0], index_path(pair_path, 0)), integer(v[k][1], index_path(pair_path, 1))});
  }
  return out;
}

void ScenarioReader::read_agent_field(const std::string& key, const json& v,
                                      const std::string& path, AgentModel& agent) const {
  if (key == "name") agent.name = string(v, path);
  else if (key == "A") agent.A = matrix(v, path);
  else if (key == "B") agent.B = matrix(v, path);
  else if (key == "C") agent.C = matrix(v, path);
  else if (key == "Q") agent.Q = matrix(v, path);
  else if (key == "R") agent.R = matrix(v, path);
  else if (key == "Q_T") agent.Q_T = matrix(v, path);
  else if (key == "x_min") agent.x_min = vector(v, path);
  else if (key == "x_max") agent.x_max = vector(v, path);
  else if (key == "u_min") agent.u_min = vector(v, path);
  else if (key == "u_max") agent.u_max = vector(v, path);
  else if (key == "x0") agent.x0 = vector(v, path);
  else if (key == "reference") agent.reference = matrix(v, path).transpose();  // rows are r_t
}

// Reads the fields present in `object` into `agent`; returns their keys.
std::set<std::string> ScenarioReader::read_agent_fields(const json& object, const std::string& path,
                                                        AgentModel& agent) const {
  if (!object.is_object()) fail(path, std::string("expected an object, got ") + object.type_name());
  check_keys(object, path, kAgentKeys, kAgentV2Keys);
  std::set<std::string> present;
  for (const auto& item : object.items()) {
    read_agent_field(item.key(), item.value(), key_path(path, item.key()), agent);
    present.insert(item.key());
  }
  return present;
}

AgentModel ScenarioReader::read_agent(const json& object, std::size_t k, const AgentModel& defaults,
                                      const std::set<std::string>& defaulted) {
  const std::string path = index_path("agents", k);
  AgentModel agent = defaults;
  const std::set<std::string> present = read_agent_fields(object, path, agent);
  for (const char* key : kAgentKeys) {
    if (present.count(key)) continue;
    if (defaulted.count(key)) {
      aliases_[key_path(path, key)] = key_path("agent_defaults", key);
    } else if (std::string(key) == "name") {
      agent.name = "agent" + std::to_string(k);
    } else {
      fail(key_path(path, key),
           std::string("missing field \"") + key + "\" (neither in the agent nor in agent_defaults)");
    }
  }
  return agent;
}

const json& ScenarioReader::agent_list(const json& root) const {
  const json& agents = member(root, "", "agents");
  if (!agents.is_array()) fail("agents", std::string("expected an array of agents, got ") + agents.type_name());
  // Before copying agent_defaults into each: "{}" is a whole agent, 3 bytes of the file.
  if (agents.size() > static_cast<std::size_t>(kMaxAgents))
    fail("agents", std::to_string(agents.size()) + " agents, at most " + std::to_string(kMaxAgents));
  return agents;
}

// Adds `more` entries of agent k to the running count; fails beyond kMaxTotalEntries.
void ScenarioReader::count_entries(double& entries, double more, std::size_t k) const {
  entries += more;
  if (entries > kMaxTotalEntries)
    fail(index_path("agents", k), "the agents' matrices exceed " + std::to_string(int(kMaxTotalEntries)) +
                                      " entries in all (limit of the reader)");
}

Problem ScenarioReader::read(const json& root) {
  if (!root.is_object()) fail("", std::string("expected a JSON object, got ") + root.type_name());
  const json& format = member(root, "", "format");
  if (!format.is_string() || format.get_ref<const std::string&>() != kScenarioFormat)
    fail("format", std::string("expected \"") + kScenarioFormat + "\", got " + describe(format));
  const json& version = member(root, "", "version");
  const bool known = version.is_number_integer() &&
                     (version.get<std::int64_t>() == 1 || version.get<std::int64_t>() == 2);
  if (!known)
    fail("version", "unsupported version " + describe(version) + " (this reader knows versions 1 and 2)");
  version_ = static_cast<int>(version.get<std::int64_t>());
  check_keys(root, "", kTopLevelKeys, kTopLevelV2Keys);
  if (root.contains("name")) string(root.at("name"), "name");  // informational only
  return version_ == 1 ? read_v1(root) : read_v2(root);
}

Problem ScenarioReader::read_v1(const json& root) {
  Problem problem;
  problem.horizon = integer(member(root, "", "horizon"), "horizon");
  problem.d_safe = number(member(root, "", "d_safe"), "d_safe");

  AgentModel defaults;
  std::set<std::string> defaulted;
  if (root.contains("agent_defaults"))
    defaulted = read_agent_fields(root.at("agent_defaults"), "agent_defaults", defaults);

  const json& agents = agent_list(root);
  double entries = 0.0;
  for (std::size_t k = 0; k < agents.size(); ++k) {
    problem.agents.push_back(read_agent(agents[k], k, defaults, defaulted));
    count_entries(entries, entry_count(problem.agents.back()), k);
  }

  problem.pairs = pairs(member(root, "", "pairs"), "pairs", problem.num_agents());
  return problem;
}

// ---- version 2: presets and shorthands ------------------------------------------------

// "1 entry", "4 entries": how many a message expects.
std::string entries_words(Eigen::Index count, const char* what = "entries") {
  const std::string plural = what;
  const std::string singular = plural.substr(0, plural.size() - 3) + "y";  // "entries" -> "entry"
  return std::to_string(count) + " " + (count == 1 ? singular : plural);
}

// An agent field of a version-2 file: the agent's own, else agent_defaults'.
struct Field {
  const json* value = nullptr;
  std::string path;  // where it is written: "agents[k].F" or "agent_defaults.F"
};

// Dynamics presets: the built-in families' agent models (scenarios/agent_models.hpp).
struct Preset {
  const char* name;
  bool double_integrator;  // x = (p, v), u = a; else x = p, u = v
  int dims;                // the position dimension
};
constexpr std::array<Preset, 4> kPresets = {{{"double_integrator_2d", true, 2},
                                             {"double_integrator_3d", true, 3},
                                             {"single_integrator_2d", false, 2},
                                             {"single_integrator_3d", false, 3}}};

std::string preset_names() {
  std::string out;
  for (const Preset& p : kPresets) out += (out.empty() ? "" : ", ") + std::string(p.name);
  return out;
}

// The state entries C's rows select when C is a 0/1 selector (each row one 1, the rest 0, no
// entry twice): where start and goal put a position. Empty when C is not one.
std::vector<Eigen::Index> selected_entries(const Matrix& C) {
  std::vector<Eigen::Index> entries;
  std::set<Eigen::Index> seen;
  for (Eigen::Index r = 0; r < C.rows(); ++r) {
    Eigen::Index entry = -1;
    for (Eigen::Index c = 0; c < C.cols(); ++c) {
      if (C(r, c) == 0.0) continue;
      if (C(r, c) != 1.0 || entry >= 0) return {};
      entry = c;
    }
    if (entry < 0 || !seen.insert(entry).second) return {};
    entries.push_back(entry);
  }
  return entries;
}

// Reads one agent of a version-2 file: presets and shorthands first expanded into the long
// form, shapes checked in the user's terms (states, entries, which dimension) before validate().
class AgentV2Reader {
 public:
  AgentV2Reader(ScenarioReader& reader, std::size_t k, const json& object, const json* defaults,
                std::optional<double> dt, int horizon);
  AgentModel read(double entries_so_far);

 private:
  const Field* field(const std::string& key) const;
  std::string own_path(const std::string& key) const { return key_path(path_, key); }
  void derived_from(const std::string& key, const Field& shorthand) { reader_.alias(own_path(key), shorthand.path); }
  void forbid_both(const char* key, const char* other, const std::string& why) const;
  const Field& required(const char* key, const std::string& hint) const;

  void read_dynamics();
  void read_explicit_dynamics();
  void read_weights();
  Matrix weight(const char* key, const Matrix* preset_value, Eigen::Index size, const std::string& words);
  void read_boxes();
  Vector box(const char* key, Eigen::Index size, const std::string& words, double unbounded) const;
  Vector box_vector(const Field& f, Eigen::Index size, const std::string& words) const;
  Vector& long_box(const std::string& key);
  void apply_shorthand(const char* key, Eigen::Index offset, const char* lower, const char* upper);
  void read_start();
  void read_reference(double entries_so_far);
  Matrix states(const Field& f) const;
  Matrix goal_reference(const Field& goal) const;
  double arrival_time(double distance) const;
  std::vector<Eigen::Index> position_entries(const Field& f, const char* long_key) const;
  Vector position(const Field& f) const;

  ScenarioReader& reader_;
  std::size_t k_;
  std::string path_;  // "agents[k]"
  std::map<std::string, Field> fields_;
  std::optional<double> dt_;
  int horizon_;
  const Preset* preset_ = nullptr;
  AgentModel preset_model_;  // the preset's matrices (weights are defaults)
  // The dimensions and how messages name them ("the state dimension n, from A").
  Eigen::Index n_ = 0, m_ = 0, d_ = 0;
  std::string n_words_, m_words_, d_words_;
  AgentModel agent_;
};

AgentV2Reader::AgentV2Reader(ScenarioReader& reader, std::size_t k, const json& object, const json* defaults,
                             std::optional<double> dt, int horizon)
    : reader_(reader), k_(k), path_(index_path("agents", k)), dt_(dt), horizon_(horizon) {
  if (!object.is_object()) reader_.fail(path_, std::string("expected an object, got ") + object.type_name());
  reader_.check_keys(object, path_, kAgentKeys, kAgentV2Keys);
  if (defaults != nullptr)
    for (const auto& item : defaults->items()) fields_[item.key()] = {&item.value(), key_path("agent_defaults", item.key())};
  for (const auto& item : object.items()) fields_[item.key()] = {&item.value(), own_path(item.key())};
  for (const auto& [key, f] : fields_)
    if (f.path != own_path(key)) reader_.alias(own_path(key), f.path);
}

const Field* AgentV2Reader::field(const std::string& key) const {
  const auto it = fields_.find(key);
  return it == fields_.end() ? nullptr : &it->second;
}

void AgentV2Reader::forbid_both(const char* key, const char* other, const std::string& why) const {
  if (field(key) && field(other))
    reader_.fail(field(key)->path, std::string("\"") + key + "\" and \"" + other + "\" both given (" + why + ")");
}

const Field& AgentV2Reader::required(const char* key, const std::string& hint) const {
  if (const Field* f = field(key)) return *f;
  reader_.fail(own_path(key), std::string("missing field \"") + key + "\" (neither in the agent nor in agent_defaults" +
                                  hint + ")");
}

AgentModel AgentV2Reader::read(double entries_so_far) {
  agent_.name = field("name") ? reader_.string(*field("name")->value, field("name")->path) : "agent" + std::to_string(k_);
  read_dynamics();
  read_weights();
  read_boxes();
  read_start();
  read_reference(entries_so_far);
  if (const Field* f = field("radius")) {
    const double radius = reader_.number(*f->value, f->path);
    if (!(std::isfinite(radius) && radius >= 0.0))
      reader_.fail(f->path, "must be finite and >= 0 m, got " + describe(*f->value));
    agent_.radius = radius;
  }
  return agent_;
}

void AgentV2Reader::read_dynamics() {
  const Field* f = field("dynamics");
  if (f == nullptr) return read_explicit_dynamics();
  for (const char* key : {"A", "B", "C"}) forbid_both(key, "dynamics", "a preset sets A, B and C: give one or the other");
  const std::string name = reader_.string(*f->value, f->path);
  for (const Preset& p : kPresets)
    if (name == p.name) preset_ = &p;
  if (preset_ == nullptr)
    reader_.fail(f->path, "unknown dynamics \"" + shortened(name) + "\" (known: " + preset_names() + ")");
  if (!dt_) reader_.fail(f->path, "\"" + name + "\" needs the top-level \"dt\" (the time step, s)");
  detail::IntegratorLimits limits;  // its weights are the families' (its boxes are not used)
  limits.dt = *dt_;
  preset_model_ = preset_->double_integrator ? detail::double_integrator(preset_->dims, limits)
                                             : detail::single_integrator(preset_->dims, limits);
  agent_.A = preset_model_.A;
  agent_.B = preset_model_.B;
  agent_.C = preset_model_.C;
  for (const char* key : {"A", "B", "C"}) derived_from(key, *f);
  n_ = agent_.A.rows(), m_ = agent_.B.cols(), d_ = agent_.C.rows();
  n_words_ = "the state dimension n of " + name;
  m_words_ = "the input dimension m of " + name;
  d_words_ = "the position dimension of " + name;
}

void AgentV2Reader::read_explicit_dynamics() {
  const std::string hint = "; or give \"dynamics\"";
  const Field& a = required("A", hint);
  const Field& b = required("B", hint);
  const Field& c = required("C", hint);
  agent_.A = reader_.matrix(*a.value, a.path);
  agent_.B = reader_.matrix(*b.value, b.path);
  agent_.C = reader_.matrix(*c.value, c.path);
  n_ = agent_.A.rows(), m_ = agent_.B.cols(), d_ = agent_.C.rows();
  // Before any vector is measured against n or m: the messages below name A, B and C.
  if (n_ < 1) reader_.fail(a.path, "empty state matrix");
  if (n_ > kMaxStateDim) reader_.fail(a.path, std::to_string(n_) + " states, at most " + std::to_string(kMaxStateDim));
  if (agent_.A.cols() != n_)
    reader_.fail(a.path, "a square matrix (n x n) expected, got " + std::to_string(n_) + " rows of " +
                             std::to_string(agent_.A.cols()) + " entries");
  if (agent_.B.rows() != n_)
    reader_.fail(b.path, std::to_string(n_) + " rows (the state dimension n, from A) expected, got " +
                             std::to_string(agent_.B.rows()));
  if (m_ < 1) reader_.fail(b.path, "no inputs (B has 0 columns)");
  if (m_ > kMaxStateDim) reader_.fail(b.path, std::to_string(m_) + " inputs, at most " + std::to_string(kMaxStateDim));
  if (agent_.C.cols() != n_)
    reader_.fail(c.path, std::to_string(n_) + " columns (the state dimension n, from A) expected, got " +
                             std::to_string(agent_.C.cols()));
  n_words_ = "the state dimension n, from A";
  m_words_ = "the input dimension m, columns of B";
  d_words_ = "the position dimension, rows of C";
}

void AgentV2Reader::read_weights() {
  const bool preset = preset_ != nullptr;
  agent_.Q = weight("Q", preset ? &preset_model_.Q : nullptr, n_, n_words_);
  agent_.R = weight("R", preset ? &preset_model_.R : nullptr, m_, m_words_);
  agent_.Q_T = weight("Q_T", preset ? &preset_model_.Q_T : nullptr, n_, n_words_);
}

// A number (times the identity), a flat array (the diagonal) or an array of rows.
Matrix AgentV2Reader::weight(const char* key, const Matrix* preset_value, Eigen::Index size,
                             const std::string& words) {
  if (field(key) == nullptr && preset_value != nullptr) {
    derived_from(key, *field("dynamics"));
    return *preset_value;
  }
  const Field& f = required(key, "; or give \"dynamics\"");
  const json& v = *f.value;
  if (v.is_array() && !v.empty() && v[0].is_array()) return reader_.matrix(v, f.path);
  if (v.is_array()) {
    const Vector diagonal = reader_.vector(v, f.path);
    if (diagonal.size() != size)
      reader_.fail(f.path, entries_words(size, "diagonal entries") + " (" + words + ") expected, got " +
                               std::to_string(diagonal.size()));
    return diagonal.asDiagonal();
  }
  if (!v.is_number() && !v.is_string())
    reader_.fail(f.path, std::string("expected a number (times the identity), a diagonal (array of numbers) or a "
                                     "matrix (array of rows), got ") + v.type_name());
  const double scale = reader_.number(v, f.path);
  if (!std::isfinite(scale)) reader_.fail(f.path, "expected a finite number, got " + describe(v));
  return scale * Matrix::Identity(size, size);
}

void AgentV2Reader::read_boxes() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  agent_.x_min = box("x_min", n_, n_words_, -kInf);
  agent_.x_max = box("x_max", n_, n_words_, kInf);
  agent_.u_min = box("u_min", m_, m_words_, -kInf);
  agent_.u_max = box("u_max", m_, m_words_, kInf);
  for (const char* key : {"p_min", "p_max", "v_max", "a_max"})
    if (field(key) && preset_ == nullptr)
      reader_.fail(field(key)->path, std::string("\"") + key +
                                         "\" needs \"dynamics\" (a preset; without one, give x_min, x_max, u_min, u_max)");
  if (preset_ == nullptr) return;
  const Eigen::Index d = preset_->dims;
  apply_shorthand("p_min", 0, "x_min", nullptr);
  apply_shorthand("p_max", 0, nullptr, "x_max");
  if (preset_->double_integrator) {
    apply_shorthand("v_max", d, "x_min", "x_max");  // x = (p, v)
    apply_shorthand("a_max", 0, "u_min", "u_max");
  } else {
    apply_shorthand("v_max", 0, "u_min", "u_max");  // u = v
    if (const Field* f = field("a_max"))
      reader_.fail(f->path, std::string("\"a_max\" is for double integrators (the input of ") + preset_->name +
                                " is its velocity: use v_max)");
  }
}

// Left out: unbounded. A number: every entry. An array: one entry per state (input).
Vector AgentV2Reader::box(const char* key, Eigen::Index size, const std::string& words, double unbounded) const {
  const Field* f = field(key);
  return f == nullptr ? Vector::Constant(size, unbounded) : box_vector(*f, size, words);
}

Vector AgentV2Reader::box_vector(const Field& f, Eigen::Index size, const std::string& words) const {
  const json& v = *f.value;
  if (v.is_array()) {
    Vector out = reader_.vector(v, f.path);
    if (out.size() != size)
      reader_.fail(f.path, entries_words(size) + " (" + words + ") expected, got " + std::to_string(out.size()));
    return out;
  }
  if (!v.is_number() && !v.is_string())
    reader_.fail(f.path, std::string("expected a number (for every entry) or an array of numbers, got ") + v.type_name());
  return Vector::Constant(size, reader_.number(v, f.path));
}

Vector& AgentV2Reader::long_box(const std::string& key) {
  if (key == "x_min") return agent_.x_min;
  if (key == "x_max") return agent_.x_max;
  return key == "u_min" ? agent_.u_min : agent_.u_max;
}

// p_min / p_max set one side; v_max / a_max bound |entry| (both sides). `offset`: where the
// shorthand's d entries start in the long box.
void AgentV2Reader::apply_shorthand(const char* key, Eigen::Index offset, const char* lower, const char* upper) {
  const Field* f = field(key);
  if (f == nullptr) return;
  const std::string sets = std::string(key) + " sets " + (lower ? lower : "") + (lower && upper ? " and " : "") +
                           (upper ? upper : "") + ": give one or the other";
  for (const char* long_key : {lower, upper})
    if (long_key) forbid_both(key, long_key, sets);
  const Eigen::Index d = preset_->dims;
  const Vector value = box_vector(*f, d, d_words_);
  const bool magnitude = lower && upper;
  if (magnitude)
    for (Eigen::Index i = 0; i < d; ++i)
      if (!(value(i) >= 0.0))
        reader_.fail(f->path, "must be >= 0 (a bound on the magnitude per axis), got " + describe(*f->value));
  if (lower) {
    long_box(lower).segment(offset, d) = magnitude ? Vector(-value) : value;
    derived_from(lower, *f);
  }
  if (upper) {
    long_box(upper).segment(offset, d) = value;
    derived_from(upper, *f);
  }
}

void AgentV2Reader::read_start() {
  forbid_both("start", "x0", "start sets x0: give one or the other");
  if (const Field* f = field("x0")) {
    agent_.x0 = reader_.vector(*f->value, f->path);
    if (agent_.x0.size() != n_)
      reader_.fail(f->path, entries_words(n_) + " (" + n_words_ + ") expected, got " +
                                std::to_string(agent_.x0.size()));
    return;
  }
  const Field* f = field("start");
  if (f == nullptr)
    reader_.fail(own_path("x0"), "missing field \"x0\" (or \"start\"): neither in the agent nor in agent_defaults");
  const std::vector<Eigen::Index> entries = position_entries(*f, "x0");
  const Vector start = position(*f);
  agent_.x0 = Vector::Zero(n_);  // at rest
  for (std::size_t r = 0; r < entries.size(); ++r) agent_.x0(entries[r]) = start(static_cast<Eigen::Index>(r));
  derived_from("x0", *f);
}

// The state entries of the position, for start and goal: C must be a 0/1 selector.
std::vector<Eigen::Index> AgentV2Reader::position_entries(const Field& f, const char* long_key) const {
  std::vector<Eigen::Index> entries = selected_entries(agent_.C);
  if (entries.empty())
    reader_.fail(f.path, "\"" + f.path.substr(f.path.rfind('.') + 1) +
                             "\" needs \"dynamics\" or a C whose rows each select one state entry (one 1, the "
                             "rest 0); give " + long_key + " otherwise");
  return entries;
}

// A position (start, goal): d finite entries.
Vector AgentV2Reader::position(const Field& f) const {
  const Vector p = reader_.vector(*f.value, f.path);
  if (p.size() != d_)
    reader_.fail(f.path, entries_words(d_) + " (" + d_words_ + ") expected, got " + std::to_string(p.size()));
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (!std::isfinite(p(i))) reader_.fail(index_path(f.path, static_cast<std::size_t>(i)), "must be finite");
  return p;
}

void AgentV2Reader::read_reference(double entries_so_far) {
  forbid_both("goal", "reference", "goal sets the reference: give one or the other");
  forbid_both("arrival", "speed", "either sets the arrival time: give one");
  for (const char* key : {"speed", "arrival"})
    if (field(key) && !field("goal")) reader_.fail(field(key)->path, std::string("\"") + key + "\" needs \"goal\"");
  if (const Field* f = field("reference")) {
    agent_.reference = states(*f);
    return;
  }
  const Field* goal = field("goal");
  if (goal == nullptr)
    reader_.fail(own_path("reference"),
                 "missing \"reference\" (or \"goal\"): neither in the agent nor in agent_defaults");
  if (!dt_) reader_.fail(goal->path, "\"goal\" needs the top-level \"dt\" (the time step, s)");
  // The goal's T + 1 states come from a few bytes of the file: count them before making them.
  reader_.count_entries(entries_so_far, static_cast<double>(n_) * (horizon_ + 1.0), k_);
  agent_.reference = goal_reference(*goal);
  derived_from("reference", *goal);
}

// One state per row, T + 1 rows of n entries (checked here to say so in these words).
Matrix AgentV2Reader::states(const Field& f) const {
  const json& v = *f.value;
  const auto expected = static_cast<std::size_t>(horizon_) + 1;
  if (v.is_array() && v.size() != expected)
    reader_.fail(f.path, std::to_string(expected) + " states (T+1) expected, got " + std::to_string(v.size()) +
                             " (one state per row)");
  for (std::size_t t = 0; v.is_array() && t < v.size(); ++t)
    if (v[t].is_array() && v[t].size() != static_cast<std::size_t>(n_))
      reader_.fail(index_path(f.path, t), entries_words(n_) + " (" + n_words_ + ") expected, got " +
                                              std::to_string(v[t].size()));
  return reader_.matrix(v, f.path).transpose();  // rows are r_t
}

// The straight line from the start position to the goal, reached at the arrival time t_a and
// held from then on; a double integrator's reference velocity is the line's before t_a, 0 after.
Matrix AgentV2Reader::goal_reference(const Field& goal) const {
  const std::vector<Eigen::Index> entries = position_entries(goal, "reference");
  const Vector to = position(goal);
  Vector from(d_);
  for (Eigen::Index r = 0; r < d_; ++r) from(r) = agent_.x0(entries[static_cast<std::size_t>(r)]);
  const double t_a = arrival_time((to - from).norm());
  const Vector velocity = t_a > 0.0 ? Vector((to - from) / t_a) : Vector::Zero(d_);
  const bool has_velocity = preset_ != nullptr && preset_->double_integrator;
  Matrix reference = Matrix::Zero(n_, horizon_ + 1);
  for (int t = 0; t <= horizon_; ++t) {
    const double time = t * *dt_;
    const bool moving = time < t_a;
    const Vector p = moving ? Vector(from + velocity * time) : to;
    for (Eigen::Index r = 0; r < d_; ++r) {
      reference(entries[static_cast<std::size_t>(r)], t) = p(r);
      if (has_velocity && moving) reference(d_ + r, t) = velocity(r);  // x = (p, v)
    }
  }
  return reference;
}

double AgentV2Reader::arrival_time(double distance) const {
  if (const Field* f = field("arrival")) return reader_.positive(*f->value, f->path, "s");
  if (const Field* f = field("speed")) return distance / reader_.positive(*f->value, f->path, "m/s");
  return horizon_ * *dt_;
}

double ScenarioReader::positive(const json& v, const std::string& path, const std::string& unit) const {
  const double x = number(v, path);
  if (!(std::isfinite(x) && x > 0.0)) fail(path, "must be finite and > 0 " + unit + ", got " + describe(v));
  return x;
}

// d_safe left out: every agent has a radius, and d_safe (the distance of agents without one)
// is only the default, 2 × the largest radius.
double ScenarioReader::d_safe_from_radii(const Problem& problem) const {
  double largest = 0.0;
  for (int k = 0; k < problem.num_agents(); ++k) {
    const auto& radius = problem.agents[static_cast<std::size_t>(k)].radius;
    if (!radius)
      fail("d_safe", "missing required field \"d_safe\" (it may be left out when every agent has a \"radius\"; agents[" +
                         std::to_string(k) + "] has none)");
    largest = std::max(largest, *radius);
  }
  if (problem.num_agents() > 0 && largest == 0.0)
    fail("d_safe", "missing required field \"d_safe\" (every radius is 0: give d_safe or a radius > 0)");
  return 2.0 * largest;
}

// ---- version 2: obstacles -----------------------------------------------------------------

const std::array<const char*, 5> kObstacleKeys = {"sphere", "box", "polytope", "polygon", "name"};
const std::array<const char*, 0> kNoKeys = {};

// Reads "obstacles": [{"sphere" | "box" | "polytope" | "polygon": {…}, "name": …}, …], shapes
// checked in the file's terms; validate() checks the rest (a box's sides, an empty or unbounded
// polytope, starts too close), its fields renamed to the file's paths.
class ObstacleReader {
 public:
  ObstacleReader(ScenarioReader& reader, int position_dim) : reader_(reader), d_(position_dim) {}
  std::vector<Obstacle> read(const json& list);

 private:
  Obstacle read_one(const json& entry, const std::string& path);
  const char* shape_key(const json& entry, const std::string& path) const;
  Obstacle sphere(const json& v, const std::string& path) const;
  Obstacle box(const json& v, const std::string& path) const;
  Obstacle polytope(const json& v, const std::string& path) const;
  Obstacle polygon(const json& v, const std::string& path) const;
  template <std::size_t N>
  const json& shape_object(const json& v, const std::string& path, const std::array<const char*, N>& keys) const;
  Vector point(const json& object, const std::string& path, const char* key) const;
  void require_entries(Eigen::Index count, const std::string& path, const char* what) const;

  ScenarioReader& reader_;
  int d_;  // the agents' position dimension; 0 without agents (validate() says so)
};

std::vector<Obstacle> ObstacleReader::read(const json& list) {
  if (!list.is_array()) reader_.fail("obstacles", std::string("expected an array of obstacles, got ") + list.type_name());
  std::vector<Obstacle> out;
  for (std::size_t k = 0; k < list.size(); ++k) out.push_back(read_one(list[k], index_path("obstacles", k)));
  return out;
}

Obstacle ObstacleReader::read_one(const json& entry, const std::string& path) {
  if (!entry.is_object()) reader_.fail(path, std::string("expected an object (one shape and a name), got ") + entry.type_name());
  reader_.check_keys(entry, path, kObstacleKeys, kNoKeys);
  const char* key = shape_key(entry, path);
  const std::string shape_path = key_path(path, key);
  const json& v = entry.at(key);
  Obstacle o = std::string(key) == "sphere" ? sphere(v, shape_path)
               : std::string(key) == "box"  ? box(v, shape_path)
               : std::string(key) == "polytope" ? polytope(v, shape_path)
                                                : polygon(v, shape_path);
  if (entry.contains("name")) o.name = reader_.string(entry.at("name"), key_path(path, "name"));
  for (const char* field : {"center", "radius", "lower", "upper", "normals", "offsets"})
    reader_.rename(key_path(path, field), std::string(key) == "polygon" ? key_path(shape_path, "vertices")
                                                                        : key_path(shape_path, field));
  return o;
}

// The one shape key of an obstacle.
const char* ObstacleReader::shape_key(const json& entry, const std::string& path) const {
  const char* found = nullptr;
  for (std::size_t k = 0; k + 1 < kObstacleKeys.size(); ++k) {
    if (!entry.contains(kObstacleKeys[k])) continue;
    if (found)
      reader_.fail(key_path(path, kObstacleKeys[k]), std::string("one shape per obstacle: \"") + found + "\" and \"" +
                                                         kObstacleKeys[k] + "\" both given");
    found = kObstacleKeys[k];
  }
  if (!found) reader_.fail(path, "an obstacle needs a shape: \"sphere\", \"box\", \"polytope\" or \"polygon\"");
  return found;
}

template <std::size_t N>
const json& ObstacleReader::shape_object(const json& v, const std::string& path,
                                         const std::array<const char*, N>& keys) const {
  if (!v.is_object()) reader_.fail(path, std::string("expected an object, got ") + v.type_name());
  reader_.check_keys(v, path, keys, kNoKeys);
  return v;
}

void ObstacleReader::require_entries(Eigen::Index count, const std::string& path, const char* what) const {
  if (d_ > 0 && count != d_)
    reader_.fail(path, entries_words(d_) + " (the agents' position dimension, rows of C) expected" + what +
                           ", got " + std::to_string(count));
}

// A point or extent of d finite entries.
Vector ObstacleReader::point(const json& object, const std::string& path, const char* key) const {
  const std::string at = key_path(path, key);
  const Vector p = reader_.vector(reader_.member(object, path, key), at);
  require_entries(p.size(), at, "");
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (!std::isfinite(p(i))) reader_.fail(index_path(at, static_cast<std::size_t>(i)), "must be finite");
  return p;
}

Obstacle ObstacleReader::sphere(const json& v, const std::string& path) const {
  const json& s = shape_object(v, path, std::array<const char*, 2>{"center", "radius"});
  const Vector center = point(s, path, "center");
  return Obstacle::sphere(center, reader_.positive(reader_.member(s, path, "radius"), key_path(path, "radius"), "m"));
}

// {"lower", "upper"} or {"center", "size"}.
Obstacle ObstacleReader::box(const json& v, const std::string& path) const {
  const json& b = shape_object(v, path, std::array<const char*, 4>{"lower", "upper", "center", "size"});
  const bool corners = b.contains("lower") || b.contains("upper");
  if (corners && (b.contains("center") || b.contains("size")))
    reader_.fail(key_path(path, b.contains("center") ? "center" : "size"),
                 "a box is \"lower\" and \"upper\", or \"center\" and \"size\": not both");
  if (corners) return Obstacle::box(point(b, path, "lower"), point(b, path, "upper"));
  const Vector center = point(b, path, "center"), size = point(b, path, "size");
  for (Eigen::Index i = 0; i < size.size(); ++i)
    if (!(size(i) > 0.0))
      reader_.fail(index_path(key_path(path, "size"), static_cast<std::size_t>(i)),
                   "must be > 0 m (the box's extent along that axis), got " + describe(b.at("size")[i]));
  return Obstacle::box(center - 0.5 * size, center + 0.5 * size);
}

Obstacle ObstacleReader::polytope(const json& v, const std::string& path) const {
  const json& p = shape_object(v, path, std::array<const char*, 2>{"normals", "offsets"});
  const std::string normals_path = key_path(path, "normals"), offsets_path = key_path(path, "offsets");
  const Matrix normals = reader_.matrix(reader_.member(p, path, "normals"), normals_path);
  if (normals.rows() == 0) reader_.fail(normals_path, "no faces: one row a_k per face of {p : a_k p <= b_k}");
  require_entries(normals.cols(), index_path(normals_path, 0), " per row");
  const Vector offsets = reader_.vector(reader_.member(p, path, "offsets"), offsets_path);
  if (offsets.size() != normals.rows())
    reader_.fail(offsets_path, entries_words(normals.rows()) + " (one b_k per row of normals) expected, got " +
                                   std::to_string(offsets.size()));
  return Obstacle::polytope(normals, offsets);
}

Obstacle ObstacleReader::polygon(const json& v, const std::string& path) const {
  const json& p = shape_object(v, path, std::array<const char*, 1>{"vertices"});
  const std::string at = key_path(path, "vertices");
  if (d_ > 0 && d_ != 2)
    reader_.fail(path, "a polygon is 2-D, the agents' positions are " + std::to_string(d_) + "-D: give a \"polytope\"");
  const json& list = reader_.member(p, path, "vertices");
  if (list.is_array() && !list.empty() && list[0].is_array() && list[0].size() != 2)
    reader_.fail(index_path(at, 0), "a vertex [x, y] expected, got " + entries_words(static_cast<Eigen::Index>(list[0].size())));
  const Matrix vertices = reader_.matrix(list, at);  // one row per vertex
  try {
    return Obstacle::polygon(vertices.transpose());
  } catch (const InvalidInputError& e) {
    reader_.fail(at, std::string(e.what()).substr(e.field().size() + 2));  // without "vertices: "
  }
}

Problem ScenarioReader::read_v2(const json& root) {
  Problem problem;
  problem.horizon = integer(member(root, "", "horizon"), "horizon");
  // Goals make T + 1 states: a horizon below 1 must not get that far.
  if (problem.horizon < 1) fail("horizon", "must be >= 1, got " + std::to_string(problem.horizon));
  std::optional<double> dt;
  if (root.contains("dt")) dt = positive(root.at("dt"), "dt", "s");
  if (root.contains("d_safe")) problem.d_safe = number(root.at("d_safe"), "d_safe");

  const json* defaults = nullptr;
  if (root.contains("agent_defaults")) {
    defaults = &root.at("agent_defaults");
    if (!defaults->is_object())
      fail("agent_defaults", std::string("expected an object, got ") + defaults->type_name());
    check_keys(*defaults, "agent_defaults", kAgentKeys, kAgentV2Keys);
  }
  const json& agents = agent_list(root);
  double entries = 0.0;
  for (std::size_t k = 0; k < agents.size(); ++k) {
    problem.agents.push_back(AgentV2Reader(*this, k, agents[k], defaults, dt, problem.horizon).read(entries));
    count_entries(entries, entry_count(problem.agents.back()), k);
  }

  if (!root.contains("d_safe")) problem.d_safe = d_safe_from_radii(problem);
  problem.pairs = root.contains("pairs") ? pairs(root.at("pairs"), "pairs", problem.num_agents())
                                         : all_pairs(problem.num_agents());
  if (root.contains("obstacles"))
    problem.obstacles = ObstacleReader(*this, problem.position_dim()).read(root.at("obstacles"));
  return problem;
}

}  // namespace

Problem read_scenario_json(const std::string& text, const std::string& source_name) {
  const json root = parse_json(text, source_name);
  const JsonLocator locator(text);
  ScenarioReader reader(source_name, locator);
  if (locator.has_duplicate_key())
    throw ParseError(source_name, locator.duplicate_line(), shortened(locator.duplicate_path()),
                     "duplicate key (a JSON object may name each key once)");
  Problem problem;
  try {
    problem = reader.read(root);
  } catch (const json::exception& e) {
    // The reader checks every type before it converts; this is the backstop that keeps a
    // missed case an error of the file instead of an abort.
    throw ParseError(source_name, 0, "", valid_utf8(without_exception_tag(e.what())));
  }
  try {
    validate(problem);
  } catch (const InvalidInputError& e) {
    // what() is "field: message"; ParseError composes its own prefix.
    std::string message = e.what();
    const std::string prefix = e.field() + ": ";
    if (!e.field().empty() && message.compare(0, prefix.size(), prefix) == 0)
      message = message.substr(prefix.size());
    throw ParseError(source_name, reader.line_for(e.field()), reader.written_field(e.field()), message);
  }
  return problem;
}

Problem read_scenario_file(const std::string& path) {
  // stat first: reading /dev/zero or a FIFO would never end, a directory "reads" as empty.
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0)
    throw ParseError(path, 0, "", std::string("cannot open scenario file: ") + std::strerror(errno));
  if (!S_ISREG(info.st_mode)) throw ParseError(path, 0, "", "not a regular file");
  if (static_cast<std::uintmax_t>(info.st_size) > kMaxScenarioFileBytes)
    throw ParseError(path, 0, "", "file of " + std::to_string(info.st_size) + " bytes exceeds the limit of " +
                                      std::to_string(kMaxScenarioFileBytes) + " bytes");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path, 0, "", "cannot open scenario file");
  std::string text;
  text.resize(static_cast<std::size_t>(info.st_size));
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));  // the file may have shrunk meanwhile
  if (in.bad()) throw ParseError(path, 0, "", "cannot read scenario file");
  return read_scenario_json(text, path);
}

}  // namespace turboadmm
