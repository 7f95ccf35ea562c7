#pragma once
// Helpers of the scenario-reader tests: edit a scenario text, find a line, catch the error, and
// compare read problems exactly (every entry, bit for bit).
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "turboadmm/errors.hpp"
#include "turboadmm/io/scenario_file.hpp"
#include "turboadmm/problem/problem.hpp"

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

inline void expect_identical(const Matrix& a, const Matrix& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Eigen::Index r = 0; r < a.rows(); ++r)
    for (Eigen::Index c = 0; c < a.cols(); ++c) EXPECT_EQ(a(r, c), b(r, c)) << what << "(" << r << ", " << c << ")";
}

inline void expect_same_dynamics_and_weights(const AgentModel& x, const AgentModel& y, const std::string& at) {
  expect_identical(x.A, y.A, at + "A");
  expect_identical(x.B, y.B, at + "B");
  expect_identical(x.C, y.C, at + "C");
  expect_identical(x.Q, y.Q, at + "Q");
  expect_identical(x.R, y.R, at + "R");
  expect_identical(x.Q_T, y.Q_T, at + "Q_T");
}

inline void expect_identical(const Obstacle& a, const Obstacle& b, const std::string& at) {
  EXPECT_EQ(a.name, b.name) << at;
  ASSERT_EQ(a.shape, b.shape) << at;
  expect_identical(a.center, b.center, at + "center");
  EXPECT_EQ(a.radius, b.radius) << at;
  expect_identical(a.lower, b.lower, at + "lower");
  expect_identical(a.upper, b.upper, at + "upper");
  expect_identical(a.normals, b.normals, at + "normals");
  expect_identical(a.offsets, b.offsets, at + "offsets");
}

inline void expect_identical(const Problem& a, const Problem& b) {
  EXPECT_EQ(a.horizon, b.horizon);
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t k = 0; k < a.obstacles.size(); ++k)
    expect_identical(a.obstacles[k], b.obstacles[k], "obstacle " + std::to_string(k) + " ");
  EXPECT_EQ(a.d_safe, b.d_safe);
  EXPECT_TRUE(a.pairs == b.pairs);
  ASSERT_EQ(a.num_agents(), b.num_agents());
  for (int k = 0; k < a.num_agents(); ++k) {
    const AgentModel& x = a.agents[k];
    const AgentModel& y = b.agents[k];
    const std::string at = "agent " + std::to_string(k) + " ";
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.radius, y.radius) << at;
    expect_same_dynamics_and_weights(x, y, at);
    expect_identical(x.x_min, y.x_min, at + "x_min");
    expect_identical(x.x_max, y.x_max, at + "x_max");
    expect_identical(x.u_min, y.u_min, at + "u_min");
    expect_identical(x.u_max, y.u_max, at + "u_max");
    expect_identical(x.x0, y.x0, at + "x0");
    expect_identical(x.reference, y.reference, at + "reference");
  }
}

}  // namespace turboadmm::test
