// Scenario reader hardening: every malformed input is a ParseError naming the file, line and
// field — overflowing numbers in each kind of field, huge integers, non-regular and oversize
// files, size limits — and never an abort or a hang.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "turboadmm/errors.hpp"
#include "turboadmm/io/scenario_file.hpp"
#include "scenario_text_helpers.hpp"

namespace turboadmm {
namespace {

using test::line_of;
using test::parse_error_of;
using test::replaced;

// One agent per line group, so that each field sits on a line of its own.
const char* const kBase = R"({
  "format": "turboadmm-scenario",
  "version": 1,
  "horizon": 2,
  "d_safe": 1.5,
  "pairs": [[0, 1]],
  "agent_defaults": {
    "A": [[1, 1], [0, 1]],
    "B": [[0.5], [1]],
    "C": [[1, 0]],
    "Q": [[1, 0], [0, 0.1]],
    "R": [[0.1]],
    "Q_T": [[10, 0], [0, 1]],
    "x_min": [-10, -2],
    "x_max": [10, 2],
    "u_min": [-1],
    "u_max": [1]
  },
  "agents": [
    {"x0": [-4, 0], "reference": [[-4, 0], [0, 0], [4, 0]]},
    {"x0": [4, 0], "reference": [[4, 0], [0, 0], [-4, 0]]}
  ]
}
)";

TEST(ScenarioHardening, BaseIsValid) { EXPECT_EQ(read_scenario_json(kBase).num_agents(), 2); }

// nlohmann throws out_of_range.406 while parsing "1e400": before, an uncaught exception.
struct OverflowCase {
  const char* from;
  const char* to;
  const char* field;
};

TEST(ScenarioHardening, OverflowingNumberInEveryFieldKind) {
  const OverflowCase cases[] = {
      {"\"version\": 1", "\"version\": 1e400", "version"},                         // integer, top level
      {"\"horizon\": 2", "\"horizon\": 1e400", "horizon"},                         // integer
      {"\"d_safe\": 1.5", "\"d_safe\": -1e400", "d_safe"},                         // number
      {"[[0, 1]]", "[[0, 1e400]]", "pairs[0][1]"},                                 // index
      {"\"A\": [[1, 1]", "\"A\": [[1, 1e400]", "agent_defaults.A[0][1]"},          // matrix entry
      {"\"C\": [[1, 0]]", "\"C\": [[1, 1E+999]]", "agent_defaults.C[0][1]"},      // C, too
      {"\"u_max\": [1]", "\"u_max\": [1e400]", "agent_defaults.u_max[0]"},         // vector entry
      {"\"x0\": [4, 0]", "\"x0\": [4, 0.1e401]", "agents[1].x0[1]"},               // agent vector
      {"[-4, 0], [0, 0], [4, 0]", "[-4, 0], [0, 1e400], [4, 0]", "agents[0].reference[1][1]"},
  };
  for (const auto& c : cases) {
    const std::string text = replaced(kBase, c.from, c.to);
    const ParseError e = parse_error_of(text);
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_EQ(e.line(), line_of(text, c.to)) << e.what();
    EXPECT_NE(std::string(e.what()).find("number overflow"), std::string::npos) << e.what();
  }
}

TEST(ScenarioHardening, HugeIntegersAreOutOfRange) {
  const OverflowCase cases[] = {
      {"\"horizon\": 2", "\"horizon\": 99999999999999999999999", "horizon"},  // beyond 64 bits: a double
      {"\"horizon\": 2", "\"horizon\": 2147483648", "horizon"},               // beyond int
      {"\"horizon\": 2", "\"horizon\": -9223372036854775808", "horizon"},
      {"[[0, 1]]", "[[0, 18446744073709551615]]", "pairs[0][1]"},
  };
  for (const auto& c : cases) {
    const ParseError e = parse_error_of(replaced(kBase, c.from, c.to));
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find("integer out of range"), std::string::npos) << e.what();
  }
}

TEST(ScenarioHardening, NonFiniteEntriesNameTheirMatrix) {
  const OverflowCase cases[] = {
      {"\"A\": [[1, 1]", "\"A\": [[1, \"inf\"]", "agents[0].A"},
      {"\"C\": [[1, 0]]", "\"C\": [[1, \"-inf\"]]", "agents[0].C"},
      {"\"R\": [[0.1]]", "\"R\": [[\"inf\"]]", "agents[0].R"},
      {"\"d_safe\": 1.5", "\"d_safe\": \"inf\"", "d_safe"},
  };
  for (const auto& c : cases) {
    const std::string text = replaced(kBase, c.from, c.to);
    const ParseError e = parse_error_of(text);
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_EQ(e.line(), line_of(text, c.to)) << e.what();  // the default, where to fix it
  }
}

TEST(ScenarioHardening, WrongShapesOfCAreNamed) {
  {  // C with n + 1 columns in one agent
    const ParseError e =
        parse_error_of(replaced(kBase, "{\"x0\": [4, 0]", "{\"C\": [[1, 0, 0]], \"x0\": [4, 0]"));
    EXPECT_EQ(e.field(), "agents[1].C") << e.what();
    EXPECT_NE(std::string(e.what()).find("expected 1x2, got 1x3"), std::string::npos) << e.what();
  }
  {  // a position dimension differing from agent 0's
    const ParseError e =
        parse_error_of(replaced(kBase, "{\"x0\": [4, 0]", "{\"C\": [[1, 0], [0, 1]], \"x0\": [4, 0]"));
    EXPECT_EQ(e.field(), "agents[1].C") << e.what();
  }
  {  // ragged C
    const ParseError e = parse_error_of(replaced(kBase, "\"C\": [[1, 0]]", "\"C\": [[1, 0], [1]]"));
    EXPECT_EQ(e.field(), "agent_defaults.C[1]") << e.what();
  }
}

TEST(ScenarioHardening, DeepNestingAndLongKeysGiveShortMessages) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const ParseError nested = parse_error_of(replaced(kBase, "\"turboadmm-scenario\"", deep));
  EXPECT_EQ(nested.field(), "format");
  EXPECT_LT(std::string(nested.what()).size(), 200u);

  const std::string key(1 << 20, 'k');
  const ParseError long_key = parse_error_of(replaced(kBase, "\"version\": 1,", "\"version\": 1, \"" + key + "\": 0,"));
  EXPECT_NE(std::string(long_key.what()).find("unknown key"), std::string::npos);
  EXPECT_LT(std::string(long_key.what()).size(), 1000u);
  EXPECT_EQ(long_key.line(), 3);
}

// nlohmann quotes the bytes it read: an unexpected 'é' after its first byte. The message
// must stay valid UTF-8 (Python decodes it strictly).
TEST(ScenarioHardening, ParseErrorMessagesAreValidUtf8) {
  const ParseError e = parse_error_of(replaced(kBase, "\"horizon\": 2", "\"horizon\": \xC3\xA9"));
  EXPECT_EQ(e.field(), "horizon");
  const std::string what = e.what();
  EXPECT_EQ(what.find('\xC3'), std::string::npos) << what;
  EXPECT_NE(what.find("invalid literal; last read: '\"horizon\": ?'"), std::string::npos) << what;
}

// Before: JsonLocator kept a hash-map entry per value, 2.4 s per million numbers.
TEST(ScenarioHardening, LargeFileWithAnUnknownKeyIsRejectedInLinearTime) {
  std::string numbers;
  for (int k = 0; k < 2000000; ++k) numbers += "0,";
  const std::string text = replaced(kBase, "\"version\": 1,", "\"version\": 1, \"bogus\": [" + numbers + "0],");
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "bogus");
  EXPECT_EQ(e.line(), 3);
}

TEST(ScenarioHardening, TooManyAgentsAreRefusedBeforeCopyingDefaults) {
  std::string agents;
  for (int k = 0; k <= kMaxAgents; ++k) agents += k ? ", {}" : "{}";
  const std::string text = replaced(kBase, R"({"x0": [-4, 0], "reference": [[-4, 0], [0, 0], [4, 0]]},
    {"x0": [4, 0], "reference": [[4, 0], [0, 0], [-4, 0]]})",
                                    agents);
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field(), "agents");
  EXPECT_NE(std::string(e.what()).find("at most 10000"), std::string::npos) << e.what();
}

TEST(ScenarioHardening, DefaultsCopiedIntoManyAgentsHitTheEntryBudget) {
  // A reference of 2 × 4001 entries in agent_defaults, taken by 5000 agents "{}": 4e7
  // entries from a file of 50 kB.
  std::string reference = "[[0, 0]";
  for (int t = 1; t <= 4000; ++t) reference += ", [0, 0]";
  reference += "]";
  std::string agents;
  for (int k = 0; k < 5000; ++k) agents += k ? ", {\"x0\": [0, 0]}" : "{\"x0\": [0, 0]}";
  std::string text = replaced(kBase, "\"horizon\": 2", "\"horizon\": 4000");
  text = replaced(text, "\"u_max\": [1]", "\"u_max\": [1], \"reference\": " + reference);
  text = replaced(text, R"({"x0": [-4, 0], "reference": [[-4, 0], [0, 0], [4, 0]]},
    {"x0": [4, 0], "reference": [[4, 0], [0, 0], [-4, 0]]})",
                  agents);
  const ParseError e = parse_error_of(text);
  EXPECT_EQ(e.field().rfind("agents[", 0), 0u) << e.what();
  EXPECT_NE(std::string(e.what()).find("entries in all"), std::string::npos) << e.what();
}

// ---- files --------------------------------------------------------------------------

ParseError file_error_of(const std::string& path) {
  try {
    read_scenario_file(path);
  } catch (const ParseError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a ParseError for " << path;
  return ParseError("", 0, "", "");
}

std::filesystem::path temp_dir() {
  const auto dir = std::filesystem::temp_directory_path() / ("turboadmm_hardening_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(ScenarioHardeningFiles, DevZeroIsRejectedAtOnce) {  // before: read for ever
  const ParseError e = file_error_of("/dev/zero");
  EXPECT_EQ(e.file(), "/dev/zero");
  EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
}

TEST(ScenarioHardeningFiles, DirectoryAndFifoAreRejected) {
  const auto dir = temp_dir();
  EXPECT_NE(std::string(file_error_of(dir.string()).what()).find("not a regular file"), std::string::npos);
  const std::string fifo = (dir / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(std::string(file_error_of(fifo).what()).find("not a regular file"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(ScenarioHardeningFiles, OversizeFileIsRejectedBeforeReading) {
  const auto dir = temp_dir();
  const std::string path = (dir / "big.json").string();
  std::ofstream(path) << kBase;
  std::filesystem::resize_file(path, kMaxScenarioFileBytes + 1);  // sparse: no disk used
  const ParseError e = file_error_of(path);
  EXPECT_NE(std::string(e.what()).find("exceeds the limit of 67108864 bytes"), std::string::npos) << e.what();
  {  // at the limit: read
    std::ofstream out(path, std::ios::trunc);
    out << kBase << std::string(kMaxScenarioFileBytes - std::string(kBase).size(), ' ');
  }
  ASSERT_EQ(std::filesystem::file_size(path), kMaxScenarioFileBytes);
  EXPECT_EQ(read_scenario_file(path).num_agents(), 2);
  std::filesystem::remove_all(dir);
}

TEST(ScenarioHardeningFiles, MissingFileSaysWhy) {
  const ParseError e = file_error_of("/nonexistent/s.json");
  EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace turboadmm
