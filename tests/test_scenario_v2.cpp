// Scenario format version 2: each shorthand equals its long form, errors in the user's terms
// with their line, and the example file solves keeping every pair's r_i + r_j.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "scenario_text_helpers.hpp"
#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::expect_identical;
using test::expect_same_dynamics_and_weights;
using test::line_of;
using test::parse_error_of;
using test::replaced;

constexpr double kInf = std::numeric_limits<double>::infinity();

Matrix rows(std::initializer_list<std::initializer_list<double>> values) {
  Matrix m(static_cast<Eigen::Index>(values.size()), static_cast<Eigen::Index>(values.begin()->size()));
  Eigen::Index r = 0;
  for (const auto& row : values) {
    Eigen::Index c = 0;
    for (double x : row) m(r, c++) = x;
    ++r;
  }
  return m;
}

Vector entries(std::initializer_list<double> values) {
  Vector v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index k = 0;
  for (double x : values) v(k++) = x;
  return v;
}

// Two 2-D double integrators by preset, T = 4, dt = 0.5: T·dt = 2 s. No d_safe, no pairs.
const char* const kBase = R"({
  "format": "turboadmm-scenario",
  "version": 2,
  "horizon": 4,
  "dt": 0.5,
  "agents": [
    {
      "name": "a",
      "dynamics": "double_integrator_2d",
      "radius": 0.5,
      "start": [0, 0],
      "goal": [4, 0]
    },
    {
      "name": "b",
      "dynamics": "double_integrator_2d",
      "radius": 0.25,
      "start": [0, 3],
      "goal": [4, 3]
    }
  ]
}
)";

// The same two agents in the long form, written out by hand.
const char* const kLongForm = R"({
  "format": "turboadmm-scenario",
  "version": 2,
  "horizon": 4,
  "d_safe": 1.0,
  "pairs": "all",
  "agent_defaults": {
    "A": [[1, 0, 0.5, 0], [0, 1, 0, 0.5], [0, 0, 1, 0], [0, 0, 0, 1]],
    "B": [[0.125, 0], [0, 0.125], [0.5, 0], [0, 0.5]],
    "C": [[1, 0, 0, 0], [0, 1, 0, 0]],
    "Q": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0.1, 0], [0, 0, 0, 0.1]],
    "R": [[0.1, 0], [0, 0.1]],
    "Q_T": [[10, 0, 0, 0], [0, 10, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
    "x_min": ["-inf", "-inf", "-inf", "-inf"],
    "x_max": ["inf", "inf", "inf", "inf"],
    "u_min": ["-inf", "-inf"],
    "u_max": ["inf", "inf"]
  },
  "agents": [
    {
      "name": "a",
      "radius": 0.5,
      "x0": [0, 0, 0, 0],
      "reference": [[0, 0, 2, 0], [1, 0, 2, 0], [2, 0, 2, 0], [3, 0, 2, 0], [4, 0, 0, 0]]
    },
    {
      "name": "b",
      "radius": 0.25,
      "x0": [0, 3, 0, 0],
      "reference": [[0, 3, 2, 0], [1, 3, 2, 0], [2, 3, 2, 0], [3, 3, 2, 0], [4, 3, 0, 0]]
    }
  ]
}
)";

// The first agent's entry of kBase, replaced by `agent`.
std::string with_first_agent(const std::string& agent) {
  return replaced(kBase, R"({
      "name": "a",
      "dynamics": "double_integrator_2d",
      "radius": 0.5,
      "start": [0, 0],
      "goal": [4, 0]
    })",
                  agent);
}

// A file of one agent, T = 4, dt = 0.5.
std::string single_agent(const std::string& agent) {
  return std::string(R"({"format": "turboadmm-scenario", "version": 2, "horizon": 4, "dt": 0.5, "agents": [)") +
         agent + "]}";
}

// ---- shorthands == long form ------------------------------------------------------------

TEST(ScenarioV2, PresetsStartAndGoalEqualTheLongForm) {
  expect_identical(read_scenario_json(kLongForm), read_scenario_json(kBase));
}

TEST(ScenarioV2, PresetsAreTheBuiltInFamiliesAgents) {
  FamilyOptions options;
  options.dt = 0.5;
  const std::string file = replaced(kBase, "\"horizon\": 4", "\"horizon\": 20");
  const Problem preset = read_scenario_json(file);
  const Problem swap = make_scenario(ScenarioFamily::Swap, 3, 0, options);
  expect_same_dynamics_and_weights(preset.agents[0], swap.agents[0], "2-D double integrator ");

  const Problem random3d = make_scenario(ScenarioFamily::Random3d, 3, 0, options);
  const Problem preset3d = read_scenario_json(single_agent(
      R"({"dynamics": "double_integrator_3d", "radius": 0.5, "x0": [0, 0, 9, 0, 0, 0], "goal": [4, 0, 9]})"));
  expect_same_dynamics_and_weights(preset3d.agents[0], random3d.agents[0], "3-D double integrator ");

  // hetero's velocity-controlled robots are single integrators (n = 2).
  const Problem hetero = make_scenario(ScenarioFamily::Hetero, 12, 0, options);
  const Problem single = read_scenario_json(with_first_agent(R"({"dynamics": "single_integrator_2d",
      "radius": 0.5, "start": [0, 0], "goal": [4, 0]})"));
  bool found = false;
  for (const AgentModel& a : hetero.agents) {
    if (a.state_dim() != 2) continue;
    expect_same_dynamics_and_weights(single.agents[0], a, "2-D single integrator ");
    found = true;
    break;
  }
  EXPECT_TRUE(found) << "test bug: hetero-12 has no single integrator";
  expect_identical(single.agents[0].reference, rows({{0, 1, 2, 3, 4}, {0, 0, 0, 0, 0}}), "single reference");
  expect_identical(single.agents[0].x0, entries({0, 0}), "single x0");
}

TEST(ScenarioV2, PresetWeightsCanBeOverridden) {
  const Problem p = read_scenario_json(with_first_agent(R"({"dynamics": "double_integrator_2d", "radius": 0.5,
      "start": [0, 0], "goal": [4, 0], "Q": 2, "R": [[1, 0.5], [0.5, 1]], "Q_T": [1, 2, 3, 4]})"));
  const AgentModel& a = p.agents[0];
  expect_identical(a.Q, 2.0 * Matrix::Identity(4, 4), "scalar Q");
  expect_identical(a.R, rows({{1, 0.5}, {0.5, 1}}), "matrix R");
  expect_identical(a.Q_T, entries({1, 2, 3, 4}).asDiagonal().toDenseMatrix(), "diagonal Q_T");
  expect_identical(a.A, p.agents[1].A, "A stays the preset's");
}

TEST(ScenarioV2, GoalWithSpeedOrArrivalTime) {
  // 4 m at 4 m/s or in 1 s: at the goal from t = 1 s (sample 2) on, velocity 0 there.
  const Matrix arrive_at_1s = rows({{0, 2, 4, 4, 4}, {0, 0, 0, 0, 0}, {4, 4, 0, 0, 0}, {0, 0, 0, 0, 0}});
  for (const char* timing : {"\"speed\": 4", "\"arrival\": 1"}) {
    const Problem p = read_scenario_json(with_first_agent(
        std::string(R"({"dynamics": "double_integrator_2d", "radius": 0.5, "start": [0, 0], "goal": [4, 0], )") +
        timing + "}"));
    expect_identical(p.agents[0].reference, arrive_at_1s, timing);
  }
}

TEST(ScenarioV2, GoalBeyondTheHorizonEndsShort) {
  // Arrival at 4 s, the horizon ends at 2 s: 1 m/s all along, ending at 2 m.
  const Problem p = read_scenario_json(with_first_agent(
      R"({"dynamics": "double_integrator_2d", "radius": 0.5, "start": [0, 0], "goal": [4, 0], "arrival": 4})"));
  expect_identical(p.agents[0].reference, rows({{0, 0.5, 1, 1.5, 2}, {0, 0, 0, 0, 0}, {1, 1, 1, 1, 1}, {0, 0, 0, 0, 0}}),
                   "reference");
}

TEST(ScenarioV2, GoalOnADiagonalAndFromX0) {
  // 3-4-5 triangle at 2.5 m/s: 2 s, velocity (1.5, 2); the start position taken from x0.
  const Problem p = read_scenario_json(with_first_agent(R"({"dynamics": "double_integrator_2d", "radius": 0.5,
      "x0": [0, 0, 7, 7], "goal": [3, 4], "speed": 2.5})"));
  const Matrix expected = rows({{0, 0.75, 1.5, 2.25, 3}, {0, 1, 2, 3, 4}, {1.5, 1.5, 1.5, 1.5, 0}, {2, 2, 2, 2, 0}});
  const Matrix& got = p.agents[0].reference;
  ASSERT_EQ(got.rows(), 4);
  ASSERT_EQ(got.cols(), 5);
  for (Eigen::Index r = 0; r < 4; ++r)
    for (Eigen::Index c = 0; c < 5; ++c) EXPECT_NEAR(got(r, c), expected(r, c), 1e-14) << r << ", " << c;
  expect_identical(p.agents[0].x0, entries({0, 0, 7, 7}), "x0 as given");
}

// A 1-D double integrator with the position second: x = (v, p), C selects entry 1.
const char* const kExplicit = R"({
  "format": "turboadmm-scenario",
  "version": 2,
  "horizon": 4,
  "dt": 0.5,
  "d_safe": 1,
  "agent_defaults": {
    "A": [[1, 0], [0.5, 1]], "B": [[0.5], [0.125]], "C": [[0, 1]], "Q": [0.1, 1], "R": 0.1, "Q_T": [[1, 0], [0, 10]]
  },
  "agents": [
    {"x_max": 5, "u_min": [-1], "start": [1], "goal": [3]},
    {"x0": [0, 9], "reference": [[0, 9], [0, 9], [0, 9], [0, 9], [0, 9]]}
  ]
}
)";

TEST(ScenarioV2, ExplicitDynamicsWithSelectorStartGoalAndShortWeights) {
  const Problem p = read_scenario_json(kExplicit);
  const AgentModel& a = p.agents[0];
  expect_identical(a.Q, rows({{0.1, 0}, {0, 1}}), "diagonal Q");
  expect_identical(a.R, rows({{0.1}}), "scalar R");
  expect_identical(a.x0, entries({0, 1}), "start");
  expect_identical(a.x_max, entries({5, 5}), "scalar x_max");
  expect_identical(a.x_min, entries({-kInf, -kInf}), "x_min left out");
  expect_identical(a.u_min, entries({-1}), "u_min");
  expect_identical(a.u_max, entries({kInf}), "u_max left out");
  // Positions only (the other entry stays 0): 1 -> 3 over 2 s.
  expect_identical(a.reference, rows({{0, 0, 0, 0, 0}, {1, 1.5, 2, 2.5, 3}}), "reference");
  EXPECT_FALSE(a.radius.has_value());
}

TEST(ScenarioV2, BoxShorthandsEqualTheLongBoxes) {
  const Problem p = read_scenario_json(with_first_agent(R"({"dynamics": "double_integrator_2d", "radius": 0.5,
      "start": [0, 0], "goal": [4, 0], "v_max": 2, "a_max": [1, 0.5], "p_min": -10, "p_max": [10, 8]})"));
  const AgentModel& a = p.agents[0];
  expect_identical(a.x_min, entries({-10, -10, -2, -2}), "x_min");
  expect_identical(a.x_max, entries({10, 8, 2, 2}), "x_max");
  expect_identical(a.u_min, entries({-1, -0.5}), "u_min");
  expect_identical(a.u_max, entries({1, 0.5}), "u_max");
  expect_identical(p.agents[1].x_max, entries({kInf, kInf, kInf, kInf}), "a preset has no boxes");

  const Problem single = read_scenario_json(with_first_agent(R"({"dynamics": "single_integrator_2d",
      "radius": 0.5, "start": [0, 0], "goal": [4, 0], "v_max": 1.5, "p_max": 9})"));
  expect_identical(single.agents[0].u_min, entries({-1.5, -1.5}), "single u_min");
  expect_identical(single.agents[0].u_max, entries({1.5, 1.5}), "single u_max");
  expect_identical(single.agents[0].x_max, entries({9, 9}), "single x_max");
  expect_identical(single.agents[0].x_min, entries({-kInf, -kInf}), "single x_min");
}

TEST(ScenarioV2, PresetAndShorthandsInAgentDefaults) {
  std::string text = replaced(kBase, "\"dynamics\": \"double_integrator_2d\",\n      \"radius\": 0.5,", "");
  text = replaced(text, "\"dynamics\": \"double_integrator_2d\",", "");
  text = replaced(text, "\"agents\": [",
                  "\"agent_defaults\": {\"dynamics\": \"double_integrator_2d\", \"v_max\": 2, \"radius\": 0.5},\n"
                  "  \"agents\": [");
  const Problem p = read_scenario_json(text);
  EXPECT_EQ(p.agents[0].radius, 0.5);
  EXPECT_EQ(p.agents[1].radius, 0.25);  // the agent's own
  expect_identical(p.agents[1].x_max, entries({kInf, kInf, 2, 2}), "v_max from the defaults");
  expect_identical(p.agents[1].A, read_scenario_json(kBase).agents[1].A, "A from the defaults' preset");
}

TEST(ScenarioV2, RadiiSetTheDefaultDSafeAndRoundTrip) {
  const Problem p = read_scenario_json(kBase);
  EXPECT_EQ(p.d_safe, 1.0);  // 2 × the largest radius
  EXPECT_TRUE(p.pairs == all_pairs(2));
  EXPECT_EQ(p.pair_distance(0, 1), 0.75);
  const std::string text = write_scenario_json(p);
  EXPECT_NE(text.find("\"version\": 2"), std::string::npos) << text;
  EXPECT_NE(text.find("\"radius\": 0.25"), std::string::npos) << text;
  EXPECT_NE(text.find("\"-inf\""), std::string::npos) << text;
  expect_identical(p, read_scenario_json(text));

  Problem without = p;  // no radius: no key
  without.agents[1].radius.reset();
  const std::string plain = write_scenario_json(without);
  EXPECT_EQ(plain.find("\"radius\": 0.25"), std::string::npos);
  expect_identical(without, read_scenario_json(plain));
}

TEST(ScenarioV2, GivenDSafeIsKeptWithRadii) {
  const Problem p = read_scenario_json(replaced(kBase, "\"dt\": 0.5,", "\"dt\": 0.5,\n  \"d_safe\": 3,"));
  EXPECT_EQ(p.d_safe, 3.0);
  EXPECT_EQ(p.pair_distance(0, 1), 0.75);
}

// ---- errors ---------------------------------------------------------------------------

void expect_error_at(const std::string& text, const std::string& field, int line, const std::string& message) {
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), field) << e.what();
  EXPECT_EQ(e.line(), line) << e.what();
  EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
}

// The error's line is the first one holding `line_text`.
void expect_error(const std::string& text, const std::string& field, const std::string& line_text,
                  const std::string& message) {
  expect_error_at(text, field, line_of(text, line_text), message);
}

TEST(ScenarioV2Errors, PresetWithA) {
  const std::string text = replaced(kBase, "\"radius\": 0.25,", "\"radius\": 0.25,\n      \"A\": [[1]],");
  expect_error(text, "agents[1].A", "\"A\": [[1]]",
               "\"A\" and \"dynamics\" both given (a preset sets A, B and C: give one or the other)");
}

TEST(ScenarioV2Errors, PresetWithoutDt) {
  const std::string text = replaced(kBase, "  \"dt\": 0.5,\n", "");
  expect_error(text, "agents[0].dynamics", "\"dynamics\"",
               "\"double_integrator_2d\" needs the top-level \"dt\" (the time step, s)");
}

TEST(ScenarioV2Errors, BadDtAndUnknownPreset) {
  expect_error(replaced(kBase, "\"dt\": 0.5", "\"dt\": 0"), "dt", "\"dt\"", "must be finite and > 0 s, got 0");
  const std::string text = replaced(kBase, "\"double_integrator_2d\"", "\"double_integrator\"");
  expect_error(text, "agents[0].dynamics", "\"dynamics\"",
               "unknown dynamics \"double_integrator\" (known: double_integrator_2d, double_integrator_3d, "
               "single_integrator_2d, single_integrator_3d)");
}

TEST(ScenarioV2Errors, GoalWithReference) {
  const std::string text =
      replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"reference\": [[0, 3, 0, 0]]");
  expect_error(text, "agents[1].goal", "\"goal\": [4, 3]",
               "\"goal\" and \"reference\" both given (goal sets the reference: give one or the other)");
}

TEST(ScenarioV2Errors, SpeedWithArrival) {
  const std::string text = replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"speed\": 1, \"arrival\": 2");
  expect_error(text, "agents[1].arrival", "\"arrival\"",
               "\"arrival\" and \"speed\" both given (either sets the arrival time: give one)");
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"speed\": -1"), "agents[1].speed",
               "\"speed\"", "must be finite and > 0 m/s, got -1");
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"reference\": [],\n      \"speed\": 1"), "agents[1].speed",
               "\"speed\"", "\"speed\" needs \"goal\"");
}

TEST(ScenarioV2Errors, BadRadius) {
  expect_error(replaced(kBase, "\"radius\": 0.25", "\"radius\": -1"), "agents[1].radius", "\"radius\": -1",
               "must be finite and >= 0 m, got -1");
  expect_error(replaced(kBase, "\"radius\": 0.25", "\"radius\": \"inf\""), "agents[1].radius", "\"radius\": \"inf\"",
               "must be finite and >= 0 m, got \"inf\"");
}

TEST(ScenarioV2Errors, ShapesInTheUsersTerms) {
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"reference\": [[0, 3, 0, 0]]"), "agents[1].reference",
               "\"reference\"", "5 states (T+1) expected, got 1 (one state per row)");
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"reference\": [[0, 3, 0, 0], [0, 3], [0, 3], [0, 3], [0, 3]]"),
               "agents[1].reference[1]", "\"reference\"",
               "4 entries (the state dimension n of double_integrator_2d) expected, got 2");
  expect_error(replaced(kBase, "\"start\": [0, 3]", "\"x0\": [0, 3]"), "agents[1].x0", "\"x0\"",
               "4 entries (the state dimension n of double_integrator_2d) expected, got 2");
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3, 0]"), "agents[1].goal", "\"goal\": [4, 3, 0]",
               "2 entries (the position dimension of double_integrator_2d) expected, got 3");
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"Q\": [1, 1, 1]"), "agents[1].Q",
               "\"Q\"", "4 diagonal entries (the state dimension n of double_integrator_2d) expected, got 3");
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"p_max\": [1, 1, 1]"),
               "agents[1].p_max", "\"p_max\"", "2 entries (the position dimension of double_integrator_2d) expected, got 3");
  // Explicit dynamics: the dimensions named by the matrices they come from.
  const std::string explicit_agent = with_first_agent(R"({"A": [[1, 1], [0, 1]], "B": [[0.5], [1]], "C": [[1, 0]],
      "Q": 1, "R": 1, "Q_T": 1, "radius": 0.5,
      "x0": [0, 0, 0, 0],
      "goal": [3]})");
  expect_error(explicit_agent, "agents[0].x0", "\"x0\"", "2 entries (the state dimension n, from A) expected, got 4");
  expect_error(replaced(explicit_agent, "\"x0\": [0, 0, 0, 0]", "\"x0\": [0, 0], \"u_max\": [1, 1]"),
               "agents[0].u_max", "\"u_max\"", "1 entry (the input dimension m, columns of B) expected, got 2");
}

TEST(ScenarioV2Errors, StartOrGoalWithoutPresetOrSelector) {
  const std::string agent = with_first_agent(R"({"A": [[1, 1], [0, 1]], "B": [[0.5], [1]], "C": [[1, 0.5]],
      "Q": 1, "R": 1, "Q_T": 1, "radius": 0.5,
      "start": [1],
      "reference": [[1, 0], [1, 0], [1, 0], [1, 0], [1, 0]]})");
  expect_error(agent, "agents[0].start", "\"start\"",
               "\"start\" needs \"dynamics\" or a C whose rows each select one state entry (one 1, the rest 0); give "
               "x0 otherwise");
  const std::string goal = replaced(replaced(agent, "\"start\": [1]", "\"x0\": [1, 0]"),
                                    "\"reference\": [[1, 0], [1, 0], [1, 0], [1, 0], [1, 0]]", "\"goal\": [2]");
  expect_error(goal, "agents[0].goal", "\"goal\"",
               "\"goal\" needs \"dynamics\" or a C whose rows each select one state entry (one 1, the rest 0); give "
               "reference otherwise");
  expect_error(replaced(kBase, "\"start\": [0, 3]", "\"start\": [0, 3], \"x0\": [0, 3, 0, 0]"), "agents[1].start",
               "\"start\": [0, 3]", "\"start\" and \"x0\" both given (start sets x0: give one or the other)");
}

TEST(ScenarioV2Errors, ShorthandConflictsAndMisuse) {
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"v_max\": 2, \"x_max\": 1"),
               "agents[1].v_max", "\"v_max\"",
               "\"v_max\" and \"x_max\" both given (v_max sets x_min and x_max: give one or the other)");
  expect_error(replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"v_max\": -2"), "agents[1].v_max",
               "\"v_max\"", "must be >= 0");
  const std::string single = replaced(kBase, "\"double_integrator_2d\",\n      \"radius\": 0.25",
                                      "\"single_integrator_2d\",\n      \"radius\": 0.25");
  expect_error(replaced(single, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"a_max\": 1"), "agents[1].a_max",
               "\"a_max\"", "\"a_max\" is for double integrators (the input of single_integrator_2d is its velocity");
  expect_error(replaced(single, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"v_max\": 1, \"u_min\": -1"),
               "agents[1].v_max", "\"v_max\"", "\"v_max\" and \"u_min\" both given (v_max sets u_min and u_max");
  const std::string explicit_agent = with_first_agent(R"({"A": [[1]], "B": [[1]], "C": [[1]], "Q": 1, "R": 1,
      "Q_T": 1, "radius": 0.5, "start": [0], "goal": [1], "p_min": 0})");
  expect_error(explicit_agent, "agents[0].p_min", "\"p_min\"", "\"p_min\" needs \"dynamics\"");
}

TEST(ScenarioV2Errors, MissingFields) {
  // A field missing from an agent: the line of the agent's '{'.
  const auto agent_b = [](const std::string& text) { return line_of(text, "\"name\": \"b\"") - 1; };
  std::string text = replaced(kBase, ",\n      \"goal\": [4, 3]", "");
  expect_error_at(text, "agents[1].reference", agent_b(text), "missing \"reference\" (or \"goal\")");
  text = replaced(kBase, "\"start\": [0, 3],\n", "");
  expect_error_at(text, "agents[1].x0", agent_b(text), "missing field \"x0\" (or \"start\")");
  text = replaced(kBase, "\"dynamics\": \"double_integrator_2d\",\n      \"radius\": 0.25,", "");
  expect_error_at(text, "agents[1].A", agent_b(text),
                  "missing field \"A\" (neither in the agent nor in agent_defaults; or give \"dynamics\")");
  expect_error_at(replaced(kBase, "\"radius\": 0.25,", ""), "d_safe", 1,
                  "missing required field \"d_safe\" (it may be left out when every agent has a \"radius\"; "
                  "agents[1] has none)");
}

TEST(ScenarioV2Errors, VersionTwoKeysInAVersionOneFile) {
  const std::string v1 = replaced(kLongForm, "\"version\": 2", "\"version\": 1");
  const std::string radius = replaced(v1, "\"radius\": 0.5,", "");  // the other agent's stays
  expect_error(radius, "agents[1].radius", "\"radius\": 0.25", "\"radius\" needs \"version\": 2 (this file is version 1)");
  const std::string no_radii = replaced(radius, "\"radius\": 0.25,", "");
  expect_error(replaced(no_radii, "\"horizon\": 4,", "\"horizon\": 4,\n  \"dt\": 0.5,"), "dt", "\"dt\"",
               "\"dt\" needs \"version\": 2");
  expect_error(replaced(no_radii, "\"x0\": [0, 3, 0, 0]", "\"start\": [0, 3]"), "agents[1].start", "\"start\"",
               "\"start\" needs \"version\": 2");
  EXPECT_EQ(read_scenario_json(no_radii).num_agents(), 2);
}

TEST(ScenarioV2Errors, UnknownVersion) {
  expect_error(replaced(kBase, "\"version\": 2", "\"version\": 3"), "version", "\"version\"",
               "unsupported version 3 (this reader knows versions 1 and 2)");
}

TEST(ScenarioV2Errors, GoalStatesCountTowardsTheEntryLimit) {
  // A few bytes, 4 × 10^7 states: refused before they are made.
  const ParseError e = parse_error_of(replaced(kBase, "\"horizon\": 4", "\"horizon\": 10000000"));
  EXPECT_EQ(e.field(), "agents[0]") << e.what();
  EXPECT_NE(std::string(e.what()).find("entries in all (limit of the reader)"), std::string::npos) << e.what();
}

TEST(ScenarioV2Errors, ValidationOfAShorthandPointsAtIt) {
  // p_min above p_max: validate() names x_min, the line is p_min's.
  const std::string text = replaced(kBase, "\"goal\": [4, 3]", "\"goal\": [4, 3],\n      \"p_min\": 5, \"p_max\": 4");
  expect_error(text, "agents[1].x_min", "\"p_min\"", "lower bound 5 > upper bound 4 at entry 0");
}

}  // namespace
}  // namespace turboadmm

namespace turboadmm {
namespace {

// ---- the example file ---------------------------------------------------------------------

TEST(ScenarioV2Example, ThreeRobotsSolveKeepingEachPairsRadii) {
  const Problem p = read_scenario_file(std::string(TURBOADMM_EXAMPLE_SCENARIOS) + "/three_robots_v2.json");
  ASSERT_EQ(p.num_agents(), 3);
  EXPECT_EQ(p.horizon, 20);
  EXPECT_EQ(p.pair_distance(0, 1), 0.8);  // two sizes of robots
  EXPECT_EQ(p.pair_distance(0, 2), 1.3);
  SqpSolver solver(make_backend("osqp"));
  solver.setup(p);
  const SqpResult result = solver.solve();
  ASSERT_EQ(result.status, Status::Solved) << result.message;
  // Recomputed from the trajectory, not from the solver's own measure.
  for (const AgentPair& pair : p.pairs)
    for (int t = 1; t <= p.horizon; ++t) {
      const Vector pi = p.agents[pair.i].C * result.trajectory.states[pair.i].col(t);
      const Vector pj = p.agents[pair.j].C * result.trajectory.states[pair.j].col(t);
      EXPECT_GE((pi - pj).norm(), p.pair_distance(pair) - 1e-6) << pair.i << "-" << pair.j << " at t = " << t;
    }
  // The goals are reached (the large robot's reference arrives at 10 m / 1.2 m/s < T·dt).
  for (int k = 0; k < p.num_agents(); ++k) {
    const Vector end = p.agents[k].C * result.trajectory.states[k].col(p.horizon);
    const Vector goal = p.agents[k].C * p.agents[k].reference.col(p.horizon);
    EXPECT_LT((end - goal).norm(), 0.5) << p.agents[k].name;
  }
}

}  // namespace
}  // namespace turboadmm
