#pragma once
// Line numbers of the values in a JSON text (internal to the scenario reader).
//
// nlohmann::json keeps no source positions, so after a successful parse we scan the
// same text once more and record, for every value, the 1-based line where it starts.
// Paths use the syntax of InvalidInputError::field(): "" for the root, "horizon",
// "agents[3]", "agents[3].Q", "agents[3].Q[1][0]".

#include <string>
#include <unordered_map>

namespace turboadmm::detail {

class JsonLocator {
 public:
  // `text` must be valid JSON (already accepted by nlohmann::json::parse).
  explicit JsonLocator(const std::string& text);

  bool contains(const std::string& path) const { return lines_.count(path) != 0; }
  // 0 when no value has this path.
  int line_of(const std::string& path) const;

  // nlohmann silently keeps the last of duplicated keys; we report the first repeat.
  bool has_duplicate_key() const { return !duplicate_path_.empty(); }
  const std::string& duplicate_path() const { return duplicate_path_; }

 private:
  std::unordered_map<std::string, int> lines_;
  std::string duplicate_path_;
};

}  // namespace turboadmm::detail
