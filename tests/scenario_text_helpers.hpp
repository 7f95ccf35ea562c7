#pragma once
// Text helpers of the scenario-reader tests: edit a scenario text, find a line, catch the error.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "turboadmm/errors.hpp"
#include "turboadmm/io/scenario_file.hpp"

namespace turboadmm::test {

inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "test bug: \"" << from << "\" not in the text";
    return text;
  }
  return text.replace(at, from.size(), to);
}

// 1-based line of the first occurrence of `needle`.
inline int line_of(const std::string& text, const std::string& needle) {
  const std::size_t at = text.find(needle);
  if (at == std::string::npos) {
    ADD_FAILURE() << "test bug: \"" << needle << "\" not in the text";
    return -1;
  }
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

inline ParseError parse_error_of(const std::string& text) {
  try {
    read_scenario_json(text, "test.json");
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "test.json");
    return e;
  }
  ADD_FAILURE() << "expected a ParseError";
  return ParseError("", -1, "<none>", "no error");
}

}  // namespace turboadmm::test
