#pragma once
// Line numbers of the values in a JSON text (internal to the scenario reader).
//
// nlohmann::json keeps no source positions, so we scan the same text again. Nothing is
// recorded per value (a file of millions of numbers would cost a string and a hash-map
// node each: 2.4 s per million numbers, measured): the constructor scans once for
// duplicate keys, and line_of() scans until the value it asks for, which happens only on
// an error. Paths use the syntax of InvalidInputError::field(): "" for the root,
// "horizon", "agents[3]", "agents[3].Q", "agents[3].Q[1][0]".

#include <string>

namespace turboadmm::detail {

class JsonLocator {
 public:
  // `text` must be valid JSON (already accepted by nlohmann::json::parse) and outlive this.
  explicit JsonLocator(const std::string& text);

  bool contains(const std::string& path) const { return line_of(path) != 0; }
  // 1-based line where the value at `path` starts; 0 when no value has this path.
  int line_of(const std::string& path) const;

  // nlohmann silently keeps the last of duplicated keys; we report the first repeat.
  bool has_duplicate_key() const { return !duplicate_path_.empty(); }
  const std::string& duplicate_path() const { return duplicate_path_; }
  int duplicate_line() const { return duplicate_line_; }  // of the repeat

 private:
  const std::string& text_;
  std::string duplicate_path_;
  int duplicate_line_ = 0;
};

}  // namespace turboadmm::detail
