// QPS export/import: exact round trips, the MPS conventions other solvers rely on, and
// line-accurate parse errors.

#include "qps_reader.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "turboadmm/errors.hpp"
#include "turboadmm/turboadmm.hpp"

namespace turboadmm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using Triplet = Eigen::Triplet<double, int>;

SparseMatrix sparse(int rows, int cols, const std::vector<Triplet>& entries) {
  SparseMatrix m(rows, cols);
  m.setFromTriplets(entries.begin(), entries.end());
  m.makeCompressed();
  return m;
}

Vector vec(std::initializer_list<double> values) {
  Vector v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

// Exact, or within 1e-15 relative (a ranged row's rebuilt bound may differ by an ulp).
::testing::AssertionResult near_exact(double a, double b) {
  if (a == b) return ::testing::AssertionSuccess();
  if (std::isfinite(a) && std::isfinite(b) &&
      std::abs(a - b) <= 1e-15 * std::max(std::abs(a), std::abs(b))) {
    return ::testing::AssertionSuccess();
  }
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%.17g vs %.17g", a, b);
  return ::testing::AssertionFailure() << buf;
}

void expect_vectors_equal(const Vector& expected, const Vector& actual, const char* what) {
  ASSERT_EQ(expected.size(), actual.size()) << what;
  for (Eigen::Index i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(near_exact(expected[i], actual[i])) << what << "[" << i << "]";
  }
}

void expect_matrices_equal(const SparseMatrix& expected, const SparseMatrix& actual,
                           const char* what) {
  ASSERT_EQ(expected.rows(), actual.rows()) << what;
  ASSERT_EQ(expected.cols(), actual.cols()) << what;
  const Eigen::MatrixXd e(expected), a(actual);
  for (Eigen::Index j = 0; j < e.cols(); ++j) {
    for (Eigen::Index i = 0; i < e.rows(); ++i) {
      EXPECT_EQ(e(i, j), a(i, j)) << what << "(" << i << "," << j << ")";
    }
  }
}

void expect_qps_equal(const SparseQP& expected, const SparseQP& actual) {
  expect_matrices_equal(expected.P, actual.P, "P");
  expect_vectors_equal(expected.q, actual.q, "q");
  EXPECT_EQ(expected.constant, actual.constant);
  expect_matrices_equal(expected.A, actual.A, "A");
  expect_vectors_equal(expected.row_lower, actual.row_lower, "row_lower");
  expect_vectors_equal(expected.row_upper, actual.row_upper, "row_upper");
  expect_vectors_equal(expected.var_lower, actual.var_lower, "var_lower");
  expect_vectors_equal(expected.var_upper, actual.var_upper, "var_upper");
}

SparseQP round_trip(const SparseQP& qp, std::string* text = nullptr) {
  std::stringstream stream;
  write_qps(qp, stream);
  if (text != nullptr) *text = stream.str();
  return read_qps(stream, "roundtrip.qps");
}

// 4 variables with free / fixed / lower-only / upper-only / boxed bounds, and rows of
// every kind: E, L, G, ranged, free.
SparseQP small_qp() {
  SparseQP qp;
  qp.P = sparse(4, 4,
                {{0, 0, 4.0}, {1, 1, 2.5}, {0, 1, -1.25}, {1, 0, -1.25}, {3, 3, 1.0 / 3.0},
                 {2, 3, 0.1}, {3, 2, 0.1}});
  qp.q = vec({1.0, -2.0, 0.0, 1e-300});
  qp.constant = 7.125;
  qp.A = sparse(5, 4,
                {{0, 0, 1.0}, {0, 1, 1.0}, {1, 1, -3.5}, {1, 3, 2.0}, {2, 0, 0.7},
                 {2, 2, -1.0}, {3, 0, 1.0 / 7.0}, {3, 1, 2.0}, {4, 3, 5.0}});
  qp.row_lower = vec({1.5, -kInf, -2.0, 0.1, -kInf});
  qp.row_upper = vec({1.5, 10.0, kInf, 0.3, kInf});
  // Variable 4 ("upper only") is also below zero: MI must precede UP for readers.
  qp.var_lower = vec({-kInf, 0.25, -1.0, -kInf});
  qp.var_upper = vec({kInf, 0.25, kInf, -3.0});
  qp.var_names = {"x_free", "x_fixed", "x_lower", "x_upper"};
  qp.row_names = {"eq", "le", "ge", "ranged", "free"};
  return qp;
}

TEST(QpsRoundTrip, SmallHandBuiltQpIsExact) {
  const SparseQP qp = small_qp();
  const SparseQP back = round_trip(qp);
  expect_qps_equal(qp, back);
  EXPECT_EQ(qp.var_names, back.var_names);
  EXPECT_EQ(qp.row_names, back.row_names);
  // Free rows are rows too (not a second objective), and keep their position.
  EXPECT_EQ(back.num_rows(), 5);
  EXPECT_EQ(back.row_lower[4], -kInf);
  EXPECT_EQ(back.row_upper[4], kInf);
}

TEST(QpsRoundTrip, WriterFollowsStandardConventions) {
  std::string text;
  round_trip(small_qp(), &text);
  std::istringstream lines(text);
  std::string line, section;
  std::vector<std::pair<std::string, std::vector<std::string>>> entries;
  while (std::getline(lines, line)) {
    std::istringstream tokens(line);
    std::vector<std::string> t;
    for (std::string s; tokens >> s;) t.push_back(s);
    if (t.empty()) continue;
    if (line[0] != ' ') {
      section = t[0];
    } else {
      entries.emplace_back(section, t);
    }
  }
  // Tokens match if equal as text or as numbers (the digits written may vary).
  auto same_token = [](const std::string& a, const std::string& b) {
    if (a == b) return true;
    char* end_a = nullptr;
    char* end_b = nullptr;
    const double x = std::strtod(a.c_str(), &end_a), y = std::strtod(b.c_str(), &end_b);
    return *end_a == '\0' && *end_b == '\0' && end_a != a.c_str() && x == y;
  };
  auto find = [&](const std::string& sec, const std::vector<std::string>& t) {
    return std::find_if(entries.begin(), entries.end(), [&](const auto& e) {
      return e.first == sec && e.second.size() == t.size() &&
             std::equal(t.begin(), t.end(), e.second.begin(), same_token);
    });
  };
  auto has = [&](const std::string& sec, const std::vector<std::string>& t) {
    return find(sec, t) != entries.end();
  };
  // Objective constant c is stored as RHS of the objective row, value -c.
  EXPECT_TRUE(has("RHS", {"RHS", "OBJ", "-7.125"}));
  EXPECT_TRUE(has("ROWS", {"N", "OBJ"}));
  EXPECT_TRUE(has("ROWS", {"E", "eq"}));
  EXPECT_TRUE(has("ROWS", {"L", "le"}));
  EXPECT_TRUE(has("ROWS", {"G", "ge"}));
  EXPECT_TRUE(has("ROWS", {"N", "free"}));
  EXPECT_TRUE(has("BOUNDS", {"FR", "BND", "x_free"}));
  EXPECT_TRUE(has("BOUNDS", {"FX", "BND", "x_fixed", "0.25"}));
  EXPECT_TRUE(has("COLUMNS", {"x_lower", "ge", "-1"}));
  EXPECT_TRUE(has("RANGES", {"RNG", "ranged", "0.19999999999999998"}));  // 0.3 - 0.1
  // QUADOBJ: lower triangle only, each entry once (first column, then row ≥ column).
  std::vector<std::vector<std::string>> quad;
  for (const auto& e : entries) {
    if (e.first == "QUADOBJ") quad.push_back(e.second);
  }
  EXPECT_EQ(quad.size(), 5u);
  EXPECT_TRUE(has("QUADOBJ", {"x_free", "x_fixed", "-1.25"}));
  EXPECT_FALSE(has("QUADOBJ", {"x_fixed", "x_free", "-1.25"}));
  EXPECT_TRUE(has("QUADOBJ", {"x_lower", "x_upper", "0.1"}));
  EXPECT_FALSE(has("QUADOBJ", {"x_upper", "x_lower", "0.1"}));
  // MI before UP: otherwise UP < 0 over the default lower bound is the CPLEX quirk.
  const auto mi = find("BOUNDS", {"MI", "BND", "x_upper"});
  const auto up = find("BOUNDS", {"UP", "BND", "x_upper", "-3"});
  ASSERT_NE(mi, entries.end());
  ASSERT_NE(up, entries.end());
  EXPECT_LT(mi - entries.begin(), up - entries.begin());
}

TEST(QpsRoundTrip, GeneratedNamesAndEmptyColumns) {
  SparseQP qp;
  qp.P = sparse(3, 3, {{1, 1, 2.0}});
  qp.q = vec({0.0, 1.0, 0.0});  // column 0 and 2 are in no row and have q = 0
  qp.A = sparse(1, 3, {{0, 1, 1.0}});
  qp.row_lower = vec({0.0});
  qp.row_upper = vec({kInf});
  qp.var_lower = vec({0.0, -1.0, -kInf});
  qp.var_upper = vec({1.0, 1.0, kInf});
  const SparseQP back = round_trip(qp);
  expect_qps_equal(qp, back);
  EXPECT_EQ(back.var_names, (std::vector<std::string>{"C0", "C1", "C2"}));
  EXPECT_EQ(back.row_names, (std::vector<std::string>{"R0"}));
  EXPECT_EQ(back.constant, 0.0);
  EXPECT_FALSE(std::signbit(back.constant));
}

TEST(QpsRoundTrip, RandomSparseQpIsExact) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> value(-10.0, 10.0);
  std::uniform_int_distribution<int> kind(0, 4);
  const int n = 50, m = 30;
  std::uniform_int_distribution<int> var(0, n - 1), row(0, m - 1);

  std::set<std::pair<int, int>> p_pattern, a_pattern;
  std::vector<Triplet> p_entries, a_entries;
  for (int i = 0; i < n; ++i) p_entries.emplace_back(i, i, std::abs(value(rng)) + 0.1);
  while (p_pattern.size() < 40) {
    const int i = var(rng), j = var(rng);
    if (i == j || !p_pattern.insert({std::max(i, j), std::min(i, j)}).second) continue;
    const double v = value(rng);
    p_entries.emplace_back(i, j, v);
    p_entries.emplace_back(j, i, v);
  }
  while (a_pattern.size() < 150) {
    const int i = row(rng), j = var(rng);
    if (a_pattern.insert({i, j}).second) a_entries.emplace_back(i, j, value(rng));
  }
  SparseQP qp;
  qp.P = sparse(n, n, p_entries);
  qp.A = sparse(m, n, a_entries);
  qp.q.resize(n);
  qp.var_lower.resize(n);
  qp.var_upper.resize(n);
  qp.row_lower.resize(m);
  qp.row_upper.resize(m);
  qp.constant = value(rng);
  // kind: 0 free, 1 fixed/equality, 2 lower only, 3 upper only, 4 both.
  auto random_bounds = [&](double& lo, double& up) {
    const double a = value(rng), b = value(rng);
    switch (kind(rng)) {
      case 0: lo = -kInf; up = kInf; break;
      case 1: lo = up = a; break;
      case 2: lo = a; up = kInf; break;
      case 3: lo = -kInf; up = a; break;
      default: lo = std::min(a, b); up = std::max(a, b); break;
    }
  };
  for (int j = 0; j < n; ++j) {
    qp.q[j] = (j % 7 == 0) ? 0.0 : value(rng);
    random_bounds(qp.var_lower[j], qp.var_upper[j]);
  }
  for (int i = 0; i < m; ++i) random_bounds(qp.row_lower[i], qp.row_upper[i]);

  const SparseQP back = round_trip(qp);
  expect_qps_equal(qp, back);
  EXPECT_EQ(back.var_names.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(back.row_names.size(), static_cast<std::size_t>(m));
}

// Ranged rows store l and u − l; the writer must still rebuild u, even with magnitudes
// far apart.
TEST(QpsRoundTrip, RangedRowsKeepBothBounds) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-20, 20);
  const int m = 200;
  std::vector<Triplet> entries;
  SparseQP qp;
  qp.row_lower.resize(m);
  qp.row_upper.resize(m);
  for (int i = 0; i < m; ++i) {
    entries.emplace_back(i, 0, 1.0);
    const double a = std::ldexp(mantissa(rng), exponent(rng));
    const double b = std::ldexp(mantissa(rng), exponent(rng));
    qp.row_lower[i] = std::min(a, b);
    qp.row_upper[i] = std::max(a, b) == std::min(a, b) ? a + 1.0 : std::max(a, b);
  }
  qp.A = sparse(m, 1, entries);
  qp.P = sparse(1, 1, {});
  qp.q = vec({0.0});
  qp.var_lower = vec({-kInf});
  qp.var_upper = vec({kInf});
  const SparseQP back = round_trip(qp);
  expect_qps_equal(qp, back);
}

TEST(QpsRoundTrip, ElasticQpKeepsItsSlacks) {
  // Elastic pair rows: slack columns with a linear cost, bounded below by 0, in the pair rows.
  const Problem p = make_crossing(3, 1);
  Linearization lin = linearize_pairs(p, reference_trajectory(p));
  lin.elastic_weight = 100.0;
  const SparseQP qp = build_centralized_qp(p, lin);
  ASSERT_EQ(qp.num_variables(), QpLayout(p).num_agent_variables() + QpLayout(p).num_pair_rows());
  std::string text;
  const SparseQP back = round_trip(qp, &text);
  expect_qps_equal(qp, back);
  EXPECT_EQ(qp.var_names, back.var_names);
  EXPECT_NE(text.find("slack_0_1_t1"), std::string::npos);
}

TEST(QpsRoundTrip, FileRoundTrip) {
  const SparseQP qp = small_qp();
  const std::string path = ::testing::TempDir() + "turboadmm_test_qps_roundtrip.qps";
  write_qps_file(qp, path, "SMALL");
  const SparseQP back = read_qps_file(path);
  std::remove(path.c_str());
  expect_qps_equal(qp, back);
  EXPECT_EQ(qp.var_names, back.var_names);
}

TEST(QpsRead, MissingFileThrowsParseErrorAtLineZero) {
  const std::string path = ::testing::TempDir() + "turboadmm_no_such_dir/missing.qps";
  try {
    read_qps_file(path);
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.file(), path);
  }
}

// A file as other tools write it: default bounds, no set names, comments, CRLF, ranges on
// E/L rows, the UP < 0 quirk.
TEST(QpsRead, ReadsStandardMpsConventions) {
  const std::string text =
      "* written by hand\r\n"
      "NAME          EXAMPLE\r\n"
      "ROWS\r\n"
      " N  COST\r\n"
      " E  e_up\r\n"
      " E  e_down\r\n"
      " L  l_rng\r\n"
      " N  spare\r\n"
      "\r\n"
      "COLUMNS\r\n"
      "    X  COST  1   e_up  1\r\n"
      "    X  e_down  2\r\n"
      "    Y  COST  -1  l_rng  3\r\n"
      "    Y  spare  9\r\n"
      "    Z  e_up  1\r\n"
      "RHS\r\n"
      "    e_up  4  e_down  -1\r\n"
      "    COST  2.5\r\n"
      "    l_rng  6\r\n"
      "RANGES\r\n"
      "    e_up  2  e_down  -3\r\n"
      "    l_rng  -1.5\r\n"
      "BOUNDS\r\n"
      " UP BND  Y  -2\r\n"
      " UP Z  5\r\n"
      " LO BND  Z  1e30\r\n"
      " MI  Z\r\n"
      "QUADOBJ\r\n"
      "    X  X  2\r\n"
      "    X  Y  0.5\r\n"
      "ENDATA\r\n";
  std::istringstream in(text);
  const SparseQP qp = read_qps(in, "example.qps");
  ASSERT_EQ(qp.num_variables(), 3);
  ASSERT_EQ(qp.num_rows(), 4);
  EXPECT_EQ(qp.var_names, (std::vector<std::string>{"X", "Y", "Z"}));
  EXPECT_EQ(qp.row_names, (std::vector<std::string>{"e_up", "e_down", "l_rng", "spare"}));
  expect_vectors_equal(vec({1.0, -1.0, 0.0}), qp.q, "q");
  EXPECT_EQ(qp.constant, -2.5);
  const Eigen::MatrixXd p(qp.P);
  EXPECT_EQ(p(0, 0), 2.0);
  EXPECT_EQ(p(0, 1), 0.5);
  EXPECT_EQ(p(1, 0), 0.5);
  EXPECT_EQ(p(1, 1), 0.0);
  const Eigen::MatrixXd a(qp.A);
  EXPECT_EQ(a(0, 0), 1.0);
  EXPECT_EQ(a(1, 0), 2.0);
  EXPECT_EQ(a(2, 1), 3.0);
  EXPECT_EQ(a(3, 1), 9.0);
  EXPECT_EQ(a(0, 2), 1.0);
  expect_vectors_equal(vec({4.0, -4.0, 4.5, -kInf}), qp.row_lower, "row_lower");
  expect_vectors_equal(vec({6.0, -1.0, 6.0, kInf}), qp.row_upper, "row_upper");
  // X: default [0, inf). Y: UP -2 over the default lower bound → (-inf, -2].
  // Z: UP 5, then LO 1e30 (= +inf in MPS), then MI → (-inf, 5].
  expect_vectors_equal(vec({0.0, -kInf, -kInf}), qp.var_lower, "var_lower");
  expect_vectors_equal(vec({kInf, -2.0, 5.0}), qp.var_upper, "var_upper");
}

TEST(QpsRead, ExplicitLowerBoundDisablesUpQuirk) {
  const std::string text =
      "NAME\nROWS\n N OBJ\nCOLUMNS\n X OBJ 1\nBOUNDS\n LO BND X 0\n UP BND X -1\nENDATA\n";
  std::istringstream in(text);
  const SparseQP qp = read_qps(in);
  EXPECT_EQ(qp.var_lower[0], 0.0);
  EXPECT_EQ(qp.var_upper[0], -1.0);
}

// Base file for the error cases; line numbers are listed on the right.
const std::string kValidFile =
    "* comment line\n"          // 1
    "NAME TEST\n"               // 2
    "ROWS\n"                    // 3
    " N  OBJ\n"                 // 4
    " L  LIM\n"                 // 5
    "\n"                        // 6
    "COLUMNS\n"                 // 7
    "    X  OBJ  1  LIM  2\n"   // 8
    "    Y  LIM  1\n"           // 9
    "RHS\n"                     // 10
    "    RHS  LIM  4\n"         // 11
    "BOUNDS\n"                  // 12
    " UP BND  X  3\n"           // 13
    "ENDATA\n";                 // 14

std::string replaced(const std::string& text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  std::string result = text;
  if (at != std::string::npos) result.replace(at, from.size(), to);
  return result;
}

// Reads `text`, expects a ParseError at `line` with `field`.
void expect_parse_error(const std::string& text, int line, const std::string& field) {
  std::istringstream in(text);
  try {
    read_qps(in, "test.qps");
    ADD_FAILURE() << "expected ParseError at line " << line;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.file(), "test.qps");
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.qps:" + std::to_string(line)), std::string::npos)
        << e.what();
  }
}

TEST(QpsRead, ValidBaseFileParses) {
  std::istringstream in(kValidFile);
  const SparseQP qp = read_qps(in, "test.qps");
  EXPECT_EQ(qp.num_variables(), 2);
  EXPECT_EQ(qp.num_rows(), 1);
  EXPECT_EQ(qp.row_upper[0], 4.0);
  EXPECT_EQ(qp.var_upper[0], 3.0);
  EXPECT_EQ(qp.var_lower[1], 0.0);
}

TEST(QpsRead, UnknownRowInColumnsReportsLine) {
  expect_parse_error(replaced(kValidFile, "Y  LIM  1", "Y  NOPE  1"), 9, "COLUMNS");
}

TEST(QpsRead, BadNumberReportsLine) {
  expect_parse_error(replaced(kValidFile, "RHS  LIM  4", "RHS  LIM  4.0x"), 11, "RHS");
  expect_parse_error(replaced(kValidFile, "X  OBJ  1", "X  OBJ  nan"), 8, "COLUMNS");
}

// Every malformed number is a ParseError naming section and line, never an exception of
// the conversion or a silently wrong value.
TEST(QpsRead, MalformedNumbersReportLine) {
  for (const char* bad : {"1e400", "-1e400", "1e99999999999999999999", "0x10", "1.5.3", "--1", "+-1", "1e",
                          "e5", ".", "-", "inf1", "nan(1)", "1,5", "\xff"}) {
    SCOPED_TRACE(bad);
    expect_parse_error(replaced(kValidFile, "RHS  LIM  4", std::string("RHS  LIM  ") + bad), 11, "RHS");
    expect_parse_error(replaced(kValidFile, "X  OBJ  1", std::string("X  OBJ  ") + bad), 8, "COLUMNS");
    expect_parse_error(replaced(kValidFile, "UP BND  X  3", std::string("UP BND  X  ") + bad), 13, "BOUNDS");
  }
}

TEST(QpsRead, MissingEndataReportsLastLine) {
  expect_parse_error(replaced(kValidFile, "ENDATA\n", ""), 13, "");
}

TEST(QpsRead, UnknownSectionReportsLine) {
  expect_parse_error(replaced(kValidFile, "BOUNDS\n", "FOOBAR\n"), 12, "FOOBAR");
}

TEST(QpsRead, OtherMalformedLinesReportLine) {
  expect_parse_error(replaced(kValidFile, " L  LIM\n", " L  OBJ\n"), 5, "ROWS");  // duplicate
  expect_parse_error(replaced(kValidFile, " L  LIM\n", " Q  LIM\n"), 5, "ROWS");
  expect_parse_error(replaced(kValidFile, "Y  LIM  1", "Y  LIM"), 9, "COLUMNS");
  expect_parse_error(replaced(kValidFile, "UP BND  X  3", "UP BND  W  3"), 13, "BOUNDS");
  expect_parse_error(replaced(kValidFile, "UP BND  X  3", "BV BND  X"), 13, "BOUNDS");
  expect_parse_error(replaced(kValidFile, "UP BND  X  3", "XX BND  X  3"), 13, "BOUNDS");
}

TEST(QpsWrite, RejectsNaN) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::ostringstream out;
  SparseQP qp = small_qp();
  qp.q[2] = nan;
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.var_upper[1] = nan;
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.row_lower[0] = nan;
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.A.coeffRef(0, 0) = nan;
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.P.coeffRef(0, 0) = nan;
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.constant = nan;
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
}

TEST(QpsWrite, RejectsNamesWithWhitespace) {
  std::ostringstream out;
  SparseQP qp = small_qp();
  qp.var_names[1] = "x fixed";
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.row_names[2] = "ge\t2";
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  EXPECT_THROW(write_qps(small_qp(), out, "TWO WORDS"), InvalidInputError);
}

TEST(QpsWrite, RejectsInconsistentInput) {
  std::ostringstream out;
  SparseQP qp = small_qp();
  qp.var_names.pop_back();
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.row_upper.resize(2);
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.q.resize(3);
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.row_names[1] = qp.row_names[0];  // duplicates would be ambiguous when read back
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.P.coeffRef(0, 1) = 5.0;  // not symmetric: the lower triangle alone would lose it
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
  qp = small_qp();
  qp.var_lower[2] = 2.0;
  qp.var_upper[2] = 1.0;
  EXPECT_THROW(write_qps(qp, out), InvalidInputError);
}

}  // namespace
}  // namespace turboadmm
