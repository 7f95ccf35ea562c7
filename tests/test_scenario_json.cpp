// Scenario JSON reader/writer: exact round trips, agent_defaults, and errors that name
// the field and the line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "turboadmm/errors.hpp"
#include "turboadmm/io/scenario_file.hpp"
#include "turboadmm/scenarios/crossing.hpp"
#include "scenario_text_helpers.hpp"
#include "test_helpers.hpp"

namespace turboadmm {
namespace {

using test::expect_identical;
using test::line_of;
using test::parse_error_of;
using test::replaced;

constexpr double kInf = std::numeric_limits<double>::infinity();

// 2D double integrator, x = (px, py, vx, vy); dt = 0.1 so that entries are not all
// short decimals and the round trip has to be exact, not just close.
AgentModel double_integrator(const std::string& name, double px, double py, int horizon) {
  AgentModel a = test::double_integrator_2d(0.1);
  a.name = name;
  a.Q = Vector((Vector(4) << 1.0, 1.0, 0.1, 0.1).finished()).asDiagonal();
  a.Q(0, 1) = a.Q(1, 0) = 1.0 / 3.0;  // symmetric, still PSD
  a.R = 0.1 * Matrix::Identity(2, 2);
  a.Q_T = 10.0 * a.Q;
  a.x_max = (Vector(4) << 10.0, 10.0, 2.0, kInf).finished();  // one unbounded velocity
  a.x_min = (Vector(4) << -10.0, -10.0, -2.0, -kInf).finished();
  a.u_max = Vector::Constant(2, 1.0);
  a.u_min = -a.u_max;
  a.x0 = (Vector(4) << px, py, 0.0, 0.0).finished();
  a.reference = Matrix(4, horizon + 1);
  for (int t = 0; t <= horizon; ++t)
    a.reference.col(t) << px * (1.0 - 2.0 * t / horizon), py + t / 7.0, -2.0 * px / horizon, 1.0 / 7.0;
  return a;
}

Problem two_agent_problem() {
  Problem p;
  p.horizon = 3;
  p.d_safe = 0.7;
  p.agents = {double_integrator("left", -4.0, 0.0, p.horizon),
              double_integrator("right \"quoted\" \xC3\xA9", 4.0, 0.3, p.horizon)};
  p.pairs = all_pairs(2);
  return p;
}

// A valid hand-written scenario using agent_defaults. Tests below edit it.
const char* const kBase = R"({
  "format": "turboadmm-scenario",
  "version": 1,
  "horizon": 3,
  "d_safe": 1.5,
  "pairs": "all",
  "agent_defaults": {
    "A": [[1, 0, 1, 0], [0, 1, 0, 1], [0, 0, 1, 0], [0, 0, 0, 1]],
    "B": [[0.5, 0], [0, 0.5], [1, 0], [0, 1]],
    "C": [[1, 0, 0, 0], [0, 1, 0, 0]],
    "Q": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0.1, 0], [0, 0, 0, 0.1]],
    "R": [[0.1, 0], [0, 0.1]],
    "Q_T": [[10, 0, 0, 0], [0, 10, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
    "x_min": [-10, -10, "-inf", -2],
    "x_max": [10, 10, "+inf", 2],
    "u_min": [-1, -1],
    "u_max": [1, 1]
  },
  "agents": [
    {
      "name": "left",
      "x0": [-4, 0, 0, 0],
      "reference": [[-4, 0, 0, 0], [-2, 0, 2, 0], [0, 0, 2, 0], [2, 0, 2, 0]]
    },
    {
      "x0": [4, 0, 0, 0],
      "reference": [[4, 0, 0, 0], [2, 0, -2, 0], [0, 0, -2, 0], [-2, 0, -2, 0]]
    }
  ]
}
)";

// ---- round trips ----------------------------------------------------------------------

TEST(ScenarioJson, RoundTripIsExact) {
  const Problem p = two_agent_problem();
  const std::string text = write_scenario_json(p, "two agents");
  expect_identical(p, read_scenario_json(text, "round-trip"));
}

TEST(ScenarioJson, RewriteGivesTheSameText) {
  const std::string text = write_scenario_json(two_agent_problem(), "two agents");
  EXPECT_EQ(write_scenario_json(read_scenario_json(text), "two agents"), text);
}

TEST(ScenarioJson, WriterUsesAllInfStringsAndName) {
  const std::string text = write_scenario_json(two_agent_problem(), "two agents");
  EXPECT_NE(text.find("\"pairs\": \"all\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"inf\""), std::string::npos);
  EXPECT_NE(text.find("\"-inf\""), std::string::npos);
  EXPECT_NE(text.find("\"name\": \"two agents\""), std::string::npos);
  EXPECT_EQ(text.find("agent_defaults"), std::string::npos);
  EXPECT_EQ(text.find("\"format\": \"turboadmm-scenario\""), 4u);  // first key
}

TEST(ScenarioJson, ExplicitPairListRoundTrips) {
  Problem p = two_agent_problem();
  p.agents.push_back(double_integrator("third", 0.0, 5.0, p.horizon));
  p.pairs = {{0, 2}, {1, 2}};
  const std::string text = write_scenario_json(p);
  EXPECT_EQ(text.find("\"all\""), std::string::npos);
  const Problem q = read_scenario_json(text);
  expect_identical(p, q);
  ASSERT_EQ(q.pairs.size(), 2u);
  EXPECT_EQ(q.pairs[0].i, 0);
  EXPECT_EQ(q.pairs[0].j, 2);
}

TEST(ScenarioJson, EmptyPairListIsNotAll) {
  Problem p = two_agent_problem();
  p.pairs.clear();
  const Problem q = read_scenario_json(write_scenario_json(p));
  EXPECT_TRUE(q.pairs.empty());
}

TEST(ScenarioJson, FileRoundTrip) {
  const Problem p = two_agent_problem();
  const std::string path = ::testing::TempDir() + "turboadmm_scenario_roundtrip.json";
  write_scenario_file(p, path, "file");
  expect_identical(p, read_scenario_file(path));
  std::remove(path.c_str());
}

TEST(ScenarioJson, MissingFileIsParseErrorWithoutLine) {
  const std::string path = ::testing::TempDir() + "turboadmm_no_such_dir/none.json";
  try {
    read_scenario_file(path);
    FAIL() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.field(), "");
  }
  EXPECT_THROW(write_scenario_file(two_agent_problem(), path), InvalidInputError);
}

TEST(ScenarioJson, WriterRejectsNaN) {
  Problem p = two_agent_problem();
  p.agents[1].Q(2, 2) = std::nan("");
  try {
    write_scenario_json(p);
    FAIL() << "expected an InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(e.field(), "agents[1].Q");
  }
}

// ---- agent_defaults -------------------------------------------------------------------

TEST(ScenarioJson, AgentDefaultsFillMissingFields) {
  const Problem p = read_scenario_json(kBase);
  ASSERT_EQ(p.num_agents(), 2);
  EXPECT_EQ(p.horizon, 3);
  EXPECT_EQ(p.d_safe, 1.5);
  EXPECT_TRUE(p.pairs == all_pairs(2));
  EXPECT_EQ(p.agents[0].name, "left");
  EXPECT_EQ(p.agents[1].name, "agent1");  // default name
  for (const AgentModel& a : p.agents) {
    ASSERT_EQ(a.A.rows(), 4);
    ASSERT_EQ(a.A.cols(), 4);
    EXPECT_EQ(a.A(0, 2), 1.0);
    EXPECT_EQ(a.A(2, 0), 0.0);
    ASSERT_EQ(a.B.rows(), 4);
    ASSERT_EQ(a.B.cols(), 2);
    EXPECT_EQ(a.B(0, 0), 0.5);
    EXPECT_EQ(a.R(1, 1), 0.1);
    EXPECT_EQ(a.x_min(2), -kInf);
    EXPECT_EQ(a.x_max(2), kInf);
    EXPECT_EQ(a.u_max(1), 1.0);
  }
  // "reference" is (T+1) x n in the file, n x (T+1) in the model.
  const Matrix& ref = p.agents[1].reference;
  ASSERT_EQ(ref.rows(), 4);
  ASSERT_EQ(ref.cols(), 4);
  EXPECT_EQ(ref(0, 1), 2.0);   // r_1 px
  EXPECT_EQ(ref(2, 1), -2.0);  // r_1 vx
  EXPECT_EQ(p.agents[1].x0(0), 4.0);
}

TEST(ScenarioJson, AgentFieldOverridesDefault) {
  const std::string text =
      replaced(kBase, "\"x0\": [4, 0, 0, 0],", "\"x0\": [4, 0, 0, 0], \"R\": [[2, 0], [0, 3]],");
  const Problem p = read_scenario_json(text);
  EXPECT_EQ(p.agents[0].R(0, 0), 0.1);
  EXPECT_EQ(p.agents[1].R(0, 0), 2.0);
  EXPECT_EQ(p.agents[1].R(1, 1), 3.0);
}

// ---- errors ---------------------------------------------------------------------------

TEST(ScenarioJsonErrors, SyntaxErrorReportsItsLine) {
  const std::string text = replaced(kBase, "\"horizon\": 3,", "\"horizon\": 3");  // missing comma
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "horizon");  // the member being read when the syntax broke
  EXPECT_EQ(e.line(), line_of(text, "\"d_safe\""));
  EXPECT_NE(std::string(e.what()).find("test.json:"), std::string::npos) << e.what();
}

TEST(ScenarioJsonErrors, TruncatedTextReportsLastLine) {
  const std::string base = kBase;
  const std::string text = base.substr(0, base.find("\"u_min\""));
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agent_defaults.x_max");  // the last member read
  EXPECT_EQ(e.line(), 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n')));
}

TEST(ScenarioJsonErrors, UnknownTopLevelKey) {
  const std::string text = replaced(kBase, "\"version\": 1,\n", "\"version\": 1,\n  \"horizn\": 3,\n");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "horizn");
  EXPECT_EQ(e.line(), line_of(text, "\"horizn\""));
}

TEST(ScenarioJsonErrors, UnknownAgentKey) {
  const std::string text =
      replaced(kBase, "\"x0\": [4, 0, 0, 0],", "\"x0\": [4, 0, 0, 0],\n      \"Qt\": [[1]],");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agents[1].Qt");
  EXPECT_EQ(e.line(), line_of(text, "\"Qt\""));
}

TEST(ScenarioJsonErrors, UnknownDefaultsKey) {
  const std::string text = replaced(kBase, "\"u_min\"", "\"u_mn\"");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agent_defaults.u_mn");
  EXPECT_EQ(e.line(), line_of(text, "\"u_mn\""));
}

TEST(ScenarioJsonErrors, MissingAgentFieldPointsAtTheAgent) {
  const std::string text = replaced(kBase, ",\n    \"u_max\": [1, 1]", "");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agents[0].u_max");
  EXPECT_EQ(e.line(), line_of(text, "\"name\": \"left\"") - 1);  // the agent's '{'
}

TEST(ScenarioJsonErrors, MissingTopLevelField) {
  const std::string text = replaced(kBase, "  \"horizon\": 3,\n", "");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "horizon");
  EXPECT_EQ(e.line(), 1);
}

TEST(ScenarioJsonErrors, StringWhereMatrixExpected) {
  const std::string text = replaced(kBase, "\"R\": [[0.1, 0], [0, 0.1]]", "\"R\": \"identity\"");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agent_defaults.R");
  EXPECT_EQ(e.line(), line_of(text, "\"R\""));
}

TEST(ScenarioJsonErrors, WrongTypeInVectorEntry) {
  const std::string text = replaced(kBase, "\"x0\": [4, 0, 0, 0]", "\"x0\": [4, 0, true, 0]");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agents[1].x0[2]");
  EXPECT_EQ(e.line(), line_of(text, "true"));
}

TEST(ScenarioJsonErrors, NonIntegerHorizon) {
  const std::string text = replaced(kBase, "\"horizon\": 3,", "\"horizon\": 3.5,");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "horizon");
  EXPECT_EQ(e.line(), 4);
}

TEST(ScenarioJsonErrors, RaggedMatrixNamesTheRow) {
  const std::string text = replaced(kBase, "\"C\": [[1, 0, 0, 0], [0, 1, 0, 0]]",
                                    "\"C\": [\n      [1, 0, 0, 0],\n      [0, 1, 0]\n    ]");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agent_defaults.C[1]");
  EXPECT_EQ(e.line(), line_of(text, "[0, 1, 0]\n"));
}

TEST(ScenarioJsonErrors, BadInfString) {
  const std::string text = replaced(kBase, "\"-inf\"", "\"-Infinity\"");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agent_defaults.x_min[2]");
  EXPECT_EQ(e.line(), line_of(text, "-Infinity"));
}

TEST(ScenarioJsonErrors, WrongFormatString) {
  const std::string text = replaced(kBase, "\"turboadmm-scenario\"", "\"turboadmm-scenarios\"");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "format");
  EXPECT_EQ(e.line(), 2);
}

TEST(ScenarioJsonErrors, WrongVersion) {  // 2 is known since format version 2
  const ParseError e = parse_error_of(replaced(kBase, "\"version\": 1,", "\"version\": 3,"));
  EXPECT_EQ(e.field(), "version");
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(std::string(e.what()).find("unsupported version 3 (this reader knows versions 1 and 2)"),
            std::string::npos) << e.what();
}

TEST(ScenarioJsonErrors, BadPairsShape) {
  const std::string text = replaced(kBase, "\"pairs\": \"all\"", "\"pairs\": [[0, 1, 1]]");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "pairs[0]");
  EXPECT_EQ(e.line(), line_of(text, "\"pairs\""));
  EXPECT_EQ(parse_error_of(replaced(kBase, "\"pairs\": \"all\"", "\"pairs\": \"none\"")).field(), "pairs");
}

TEST(ScenarioJsonErrors, DuplicateKey) {
  const std::string text = replaced(kBase, "\"d_safe\": 1.5,\n", "\"d_safe\": 1.5,\n  \"d_safe\": 2.5,\n");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "d_safe");
  EXPECT_EQ(e.line(), line_of(text, "\"d_safe\": 2.5"));
}

TEST(ScenarioJsonErrors, ValidationNegativeDefiniteR) {
  const std::string text =
      replaced(kBase, "\"x0\": [4, 0, 0, 0],", "\"x0\": [4, 0, 0, 0],\n      \"R\": [[-1, 0], [0, -1]],");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agents[1].R");
  EXPECT_EQ(e.line(), line_of(text, "[[-1, 0]"));
  // The message is validate()'s; the field must not be repeated as its prefix.
  const std::string what = e.what();
  EXPECT_EQ(what.find("agents[1].R"), what.rfind("agents[1].R")) << what;
}

TEST(ScenarioJsonErrors, ValidationOfDefaultedFieldPointsAtTheDefault) {
  const std::string text = replaced(kBase, "\"R\": [[0.1, 0], [0, 0.1]]", "\"R\": [[0.1, 0], [0, -0.1]]");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agents[0].R");
  EXPECT_EQ(e.line(), line_of(text, "\"R\""));
}

TEST(ScenarioJsonErrors, ValidationStartsCloserThanDSafe) {
  const std::string text = replaced(kBase, "\"x0\": [4, 0, 0, 0]", "\"x0\": [-3, 0, 0, 0]");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field().rfind("agents[", 0), 0u) << e.field();
  EXPECT_GT(e.line(), 0);
}

// Escaped quotes and brackets in strings, and a key spelled with a \u escape, must not
// throw the line bookkeeping off.
TEST(ScenarioJsonErrors, EscapesDoNotConfuseLineNumbers) {
  std::string text = replaced(kBase, "\"name\": \"left\"",
                              "\"name\": \"l\\\"e{f[t\\\\\\\" \\u00e9 ]}\"");
  text = replaced(text, "\"x0\": [4, 0, 0, 0],", "\"x0\": [4, 0, 0, 0],\n      \"\\u0052\": [[0, 0], [0, 0]],");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agents[1].R");
  EXPECT_EQ(e.line(), line_of(text, "\"\\u0052\""));
}

}  // namespace
}  // namespace turboadmm
