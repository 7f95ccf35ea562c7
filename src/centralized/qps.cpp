// QPS export/import: the Maros–Mészáros extension of free MPS (see qps.hpp).
//
// Conventions beyond the header's:
//  * Values with |v| >= 1e30 in RHS, RANGES and BOUNDS mean infinity, as in most MPS
//    tools; the writer treats such bounds as infinite too, so both sides agree.
//  * Numbers are written in the shortest form that reads back to the same double and
//    parsed independently of the C locale.
//  * Reader extensions: QMATRIX (the full matrix, not mirrored) and OBJSENSE MIN.

#include "turboadmm/qps.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <locale>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "turboadmm/errors.hpp"

// std::to_chars/from_chars for double arrived late in some standard libraries (libc++).
#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L && \
    !defined(TURBOADMM_QPS_PORTABLE_NUMBERS)
#define TURBOADMM_QPS_CHARCONV 1
#else
#define TURBOADMM_QPS_CHARCONV 0
#endif

namespace turboadmm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// MPS files conventionally spell infinity as 1e30 (or more).
constexpr double kMpsInfinity = 1e30;
const char* const kObjectiveName = "OBJ";

bool is_neg_inf(double v) { return v <= -kMpsInfinity; }
bool is_pos_inf(double v) { return v >= kMpsInfinity; }

// ---------------------------------------------------------------------------------------
// Numbers

std::string format_number(double v) {
#if TURBOADMM_QPS_CHARCONV
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round trip
  return std::string(buf, res.ptr);
#else
  // The fewest digits (up to 17, always enough) that read back to the same double.
  std::string text;
  for (int digits = 15; digits <= 17; ++digits) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    out.precision(digits);
    out << v;
    text = out.str();
    std::istringstream in(text);
    in.imbue(std::locale::classic());
    double back = 0.0;
    if (in >> back && back == v) break;
  }
  return text;
#endif
}

bool equals_ignore_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto ca = static_cast<unsigned char>(a[i]);
    const auto cb = static_cast<unsigned char>(b[i]);
    if (std::tolower(ca) != std::tolower(cb)) return false;
  }
  return true;
}

// Parses a whole token as a finite or infinite double; NaN and trailing junk fail.
bool parse_number(std::string_view token, double& value) {
  bool negative = false;
  std::string_view body = token;
  if (!body.empty() && (body.front() == '+' || body.front() == '-')) {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  if (body.empty() || body.front() == '+' || body.front() == '-') return false;
  if (equals_ignore_case(body, "inf") || equals_ignore_case(body, "infinity")) {
    value = negative ? -kInf : kInf;
    return true;
  }
  if (!(std::isdigit(static_cast<unsigned char>(body.front())) || body.front() == '.')) {
    return false;  // rejects "nan" and friends
  }
#if TURBOADMM_QPS_CHARCONV
  double v = 0.0;
  const auto res = std::from_chars(body.data(), body.data() + body.size(), v);
  if (res.ec != std::errc() || res.ptr != body.data() + body.size()) return false;
#else
  std::istringstream s{std::string(body)};
  s.imbue(std::locale::classic());
  double v = 0.0;
  s >> v;
  if (s.fail() || s.peek() != std::char_traits<char>::eof()) return false;
#endif
  value = negative ? -v : v;
  return true;
}

// ---------------------------------------------------------------------------------------
// Writer

bool has_whitespace(const std::string& s) {
  return std::any_of(s.begin(), s.end(),
                     [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; });
}

std::string indexed(const std::string& field, std::size_t i) {
  return field + "[" + std::to_string(i) + "]";
}

void check_finite(const SparseMatrix& m, const std::string& field) {
  for (int j = 0; j < m.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(m, j); it; ++it) {
      if (!std::isfinite(it.value())) {
        throw InvalidInputError(field + "(" + std::to_string(it.row()) + "," +
                                    std::to_string(it.col()) + ")",
                                "must be finite");
      }
    }
  }
}

void check_bounds(const Vector& lower, const Vector& upper, const std::string& lower_field,
                  const std::string& upper_field) {
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    const double lo = lower[i], up = upper[i];
    if (std::isnan(lo)) throw InvalidInputError(indexed(lower_field, i), "is NaN");
    if (std::isnan(up)) throw InvalidInputError(indexed(upper_field, i), "is NaN");
    if (is_pos_inf(lo)) throw InvalidInputError(indexed(lower_field, i), "is +infinity");
    if (is_neg_inf(up)) throw InvalidInputError(indexed(upper_field, i), "is -infinity");
    if (lo > up) {
      throw InvalidInputError(indexed(lower_field, i),
                              "exceeds " + indexed(upper_field, i));
    }
  }
}

// P must be symmetric: only its lower triangle is written.
void check_symmetric(const SparseMatrix& p) {
  const SparseMatrix pt = p.transpose();
  const SparseMatrix diff = p - pt;
  for (int j = 0; j < diff.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(diff, j); it; ++it) {
      if (it.value() != 0.0) {
        throw InvalidInputError("qp.P", "is not symmetric at (" + std::to_string(it.row()) +
                                            "," + std::to_string(it.col()) + ")");
      }
    }
  }
}

void check_sizes(const SparseQP& qp) {
  const Eigen::Index n = qp.q.size();
  const Eigen::Index m = qp.A.rows();
  const bool empty_p = qp.P.rows() == 0 && qp.P.cols() == 0;  // LP
  if (!empty_p && (qp.P.rows() != n || qp.P.cols() != n)) {
    throw InvalidInputError("qp.P", "must be " + std::to_string(n) + "x" + std::to_string(n));
  }
  if (qp.A.cols() != n && !(m == 0 && qp.A.cols() == 0)) {
    throw InvalidInputError("qp.A", "must have " + std::to_string(n) + " columns");
  }
  if (qp.row_lower.size() != m || qp.row_upper.size() != m) {
    throw InvalidInputError("qp.row_lower", "row bounds must have " + std::to_string(m) +
                                                " entries (rows of A)");
  }
  if (qp.var_lower.size() != n || qp.var_upper.size() != n) {
    throw InvalidInputError("qp.var_lower", "variable bounds must have " +
                                                std::to_string(n) + " entries (size of q)");
  }
  if (!qp.var_names.empty() && static_cast<Eigen::Index>(qp.var_names.size()) != n) {
    throw InvalidInputError("qp.var_names", "must be empty or have one name per variable");
  }
  if (!qp.row_names.empty() && static_cast<Eigen::Index>(qp.row_names.size()) != m) {
    throw InvalidInputError("qp.row_names", "must be empty or have one name per row");
  }
}

void check_values(const SparseQP& qp) {
  for (Eigen::Index i = 0; i < qp.q.size(); ++i) {
    if (!std::isfinite(qp.q[i])) throw InvalidInputError(indexed("qp.q", i), "must be finite");
  }
  if (!std::isfinite(qp.constant)) throw InvalidInputError("qp.constant", "must be finite");
  check_finite(qp.P, "qp.P");
  check_finite(qp.A, "qp.A");
  check_bounds(qp.row_lower, qp.row_upper, "qp.row_lower", "qp.row_upper");
  check_bounds(qp.var_lower, qp.var_upper, "qp.var_lower", "qp.var_upper");
}

// The given names, or generated ones; either way unique and free of whitespace, since a
// name with a space would split into two tokens.
std::vector<std::string> make_names(const std::vector<std::string>& given, Eigen::Index count,
                                    const char* prefix, const std::string& field,
                                    bool reserve_objective) {
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(count));
  for (Eigen::Index k = 0; k < count; ++k) {
    names.push_back(given.empty() ? prefix + std::to_string(k)
                                  : given[static_cast<std::size_t>(k)]);
  }
  std::unordered_set<std::string> seen;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string& s = names[k];
    if (s.empty()) throw InvalidInputError(indexed(field, k), "is empty");
    if (has_whitespace(s)) {
      throw InvalidInputError(indexed(field, k), "'" + s + "' contains whitespace");
    }
    if (reserve_objective && s == kObjectiveName) {
      throw InvalidInputError(indexed(field, k),
                              "'" + s + "' is reserved for the objective row");
    }
    if (!seen.insert(s).second) {
      throw InvalidInputError(indexed(field, k), "duplicate name '" + s + "'");
    }
  }
  return names;
}

struct RowEncoding {
  char type = 'N';
  double rhs = 0.0;
  bool has_range = false;
  double range = 0.0;
};

// l ≤ a·z ≤ u as an MPS row. A ranged row stores one bound as RHS and rebuilds the other
// as rhs ± |R|; pick the encoding (and R within an ulp) that rebuilds it exactly.
RowEncoding encode_row(double lo, double up) {
  const bool lo_inf = is_neg_inf(lo), up_inf = is_pos_inf(up);
  if (lo_inf && up_inf) return {'N', 0.0, false, 0.0};
  if (lo_inf) return {'L', up, false, 0.0};
  if (up_inf) return {'G', lo, false, 0.0};
  if (lo == up) return {'E', lo, false, 0.0};
  const double d = up - lo;
  const double candidates[] = {d, std::nextafter(d, 0.0), std::nextafter(d, kInf)};
  for (double r : candidates) {
    if (lo + r == up) return {'G', lo, true, r};
  }
  for (double r : candidates) {
    if (up - r == lo) return {'L', up, true, r};
  }
  // Keep the smaller-magnitude bound exact: the rebuilt one errs by an ulp of the larger.
  return std::abs(lo) <= std::abs(up) ? RowEncoding{'G', lo, true, d}
                                      : RowEncoding{'L', up, true, d};
}

void write_line(std::ostream& out, std::initializer_list<std::string_view> fields) {
  out << "   ";
  for (std::string_view f : fields) out << ' ' << f;
  out << '\n';
}

void write_rows(std::ostream& out, const std::vector<RowEncoding>& rows,
                const std::vector<std::string>& row_names) {
  out << "ROWS\n";
  out << " N  " << kObjectiveName << '\n';
  for (std::size_t i = 0; i < rows.size(); ++i) {
    out << ' ' << rows[i].type << "  " << row_names[i] << '\n';
  }
}

void write_columns(std::ostream& out, const SparseQP& qp,
                   const std::vector<std::string>& var_names,
                   const std::vector<std::string>& row_names) {
  out << "COLUMNS\n";
  const bool has_a = qp.A.cols() == qp.q.size();
  for (Eigen::Index j = 0; j < qp.q.size(); ++j) {
    const std::string& col = var_names[static_cast<std::size_t>(j)];
    bool written = false;
    if (qp.q[j] != 0.0) {
      write_line(out, {col, kObjectiveName, format_number(qp.q[j])});
      written = true;
    }
    if (has_a) {
      for (SparseMatrix::InnerIterator it(qp.A, static_cast<int>(j)); it; ++it) {
        write_line(out, {col, row_names[static_cast<std::size_t>(it.row())],
                         format_number(it.value())});
        written = true;
      }
    }
    // A column must appear at least once to exist at all.
    if (!written) write_line(out, {col, kObjectiveName, "0"});
  }
}

void write_rhs_and_ranges(std::ostream& out, const SparseQP& qp,
                          const std::vector<RowEncoding>& rows,
                          const std::vector<std::string>& row_names) {
  out << "RHS\n";
  // The objective row's RHS is minus the objective constant.
  if (qp.constant != 0.0) write_line(out, {"RHS", kObjectiveName, format_number(-qp.constant)});
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].type != 'N' && rows[i].rhs != 0.0) {
      write_line(out, {"RHS", row_names[i], format_number(rows[i].rhs)});
    }
  }
  const bool any_range = std::any_of(rows.begin(), rows.end(),
                                     [](const RowEncoding& r) { return r.has_range; });
  if (!any_range) return;
  out << "RANGES\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].has_range) write_line(out, {"RNG", row_names[i], format_number(rows[i].range)});
  }
}

void write_bounds(std::ostream& out, const SparseQP& qp,
                  const std::vector<std::string>& var_names) {
  out << "BOUNDS\n";
  for (Eigen::Index j = 0; j < qp.q.size(); ++j) {
    const std::string& col = var_names[static_cast<std::size_t>(j)];
    const double lo = qp.var_lower[j], up = qp.var_upper[j];
    const bool lo_inf = is_neg_inf(lo), up_inf = is_pos_inf(up);
    if (lo_inf && up_inf) {
      write_line(out, {"FR", "BND", col});
    } else if (!lo_inf && !up_inf && lo == up) {
      write_line(out, {"FX", "BND", col, format_number(lo)});
    } else {
      // The lower bound goes first: an UP < 0 seen while the lower bound is still the
      // default 0 would make readers drop the lower bound to -inf.
      if (lo_inf) {
        write_line(out, {"MI", "BND", col});
      } else {
        write_line(out, {"LO", "BND", col, format_number(lo)});
      }
      if (!up_inf) write_line(out, {"UP", "BND", col, format_number(up)});
    }
  }
}

void write_quadobj(std::ostream& out, const SparseQP& qp,
                   const std::vector<std::string>& var_names) {
  if (qp.P.nonZeros() == 0) return;
  out << "QUADOBJ\n";
  for (int j = 0; j < qp.P.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(qp.P, j); it; ++it) {
      if (it.row() < j) continue;  // lower triangle only; the reader mirrors it
      write_line(out, {var_names[static_cast<std::size_t>(j)],
                       var_names[static_cast<std::size_t>(it.row())],
                       format_number(it.value())});
    }
  }
}

// ---------------------------------------------------------------------------------------
// Reader

enum class Section { kNone, kName, kObjsense, kRows, kColumns, kRhs, kRanges, kBounds,
                     kQuadobj, kQmatrix, kEnd };

struct SectionKeyword {
  const char* keyword;
  Section section;
};

constexpr SectionKeyword kSections[] = {
    {"NAME", Section::kName},         {"OBJSENSE", Section::kObjsense},
    {"ROWS", Section::kRows},         {"COLUMNS", Section::kColumns},
    {"RHS", Section::kRhs},           {"RANGES", Section::kRanges},
    {"BOUNDS", Section::kBounds},     {"QUADOBJ", Section::kQuadobj},
    {"QMATRIX", Section::kQmatrix},   {"ENDATA", Section::kEnd},
};

std::vector<std::string_view> tokenize(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

struct RowData {
  char type = 'N';
  double rhs = 0.0;
  bool has_rhs = false;
  bool has_range = false;
  double range = 0.0;
};

struct ColumnBounds {
  double lower = 0.0;
  double upper = kInf;
  bool lower_set = false;  // for the "UP < 0 with default lower" quirk
};

using Triplet = Eigen::Triplet<double, int>;

class QpsParser {
 public:
  explicit QpsParser(std::string source) : source_(std::move(source)) {}

  SparseQP parse(std::istream& in);

 private:
  [[noreturn]] void fail(const std::string& message) const {
    throw ParseError(source_, line_number_, field_, message);
  }

  void start_section(const std::vector<std::string_view>& tokens);
  void require_seen(Section needed, const char* name);
  void parse_data(const std::vector<std::string_view>& tokens);
  void parse_objsense(std::string_view sense);
  void parse_row(const std::vector<std::string_view>& tokens);
  void parse_column(const std::vector<std::string_view>& tokens);
  void parse_rhs_or_range(const std::vector<std::string_view>& tokens, bool is_range);
  void parse_bound(const std::vector<std::string_view>& tokens);
  void parse_quadratic(const std::vector<std::string_view>& tokens, bool mirror);

  double number(std::string_view token) const;
  double mps_number(std::string_view token) const;  // 1e30 and above mean infinity
  int column_index(std::string_view name) const;
  // Row index, -1 for the objective row, -2 when unknown.
  int row_index(std::string_view name) const;
  void check_set_name(std::string& set, std::string_view token, const char* what);

  SparseQP finish() const;

  std::string source_;
  int line_number_ = 0;
  std::string field_;
  Section section_ = Section::kNone;
  std::vector<bool> seen_ = std::vector<bool>(static_cast<int>(Section::kEnd) + 1, false);

  std::string objective_name_;
  double objective_rhs_ = 0.0;
  bool has_objective_rhs_ = false;
  std::vector<std::string> row_names_;
  std::vector<RowData> rows_;
  std::unordered_map<std::string, int> row_lookup_;
  std::vector<std::string> col_names_;
  std::unordered_map<std::string, int> col_lookup_;
  std::vector<double> q_;
  std::vector<ColumnBounds> bounds_;
  std::vector<Triplet> a_entries_, p_entries_;
  std::string rhs_set_, range_set_, bound_set_;
};

SparseQP QpsParser::parse(std::istream& in) {
  std::string line;
  while (std::getline(in, line)) {
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();  // CRLF files
    if (line.empty() || line[0] == '*') continue;
    const std::vector<std::string_view> tokens = tokenize(line);
    if (tokens.empty()) continue;
    if (!std::isspace(static_cast<unsigned char>(line[0]))) {
      start_section(tokens);
      if (section_ == Section::kEnd) return finish();
    } else {
      parse_data(tokens);
    }
  }
  if (in.bad()) fail("read error");
  field_.clear();
  fail("missing ENDATA");
}

void QpsParser::start_section(const std::vector<std::string_view>& tokens) {
  field_ = std::string(tokens[0]);
  const auto* match = std::find_if(std::begin(kSections), std::end(kSections),
                                   [&](const SectionKeyword& s) { return tokens[0] == s.keyword; });
  if (match == std::end(kSections)) fail("unknown section '" + field_ + "'");
  section_ = match->section;
  if (seen_[static_cast<int>(section_)]) fail("duplicate section");
  seen_[static_cast<int>(section_)] = true;
  switch (section_) {
    case Section::kColumns:
      require_seen(Section::kRows, "ROWS");
      break;
    case Section::kRhs:
    case Section::kRanges:
    case Section::kBounds:
    case Section::kQuadobj:
    case Section::kQmatrix:
      require_seen(Section::kColumns, "COLUMNS");
      break;
    default:
      break;
  }
  if (section_ == Section::kQuadobj && seen_[static_cast<int>(Section::kQmatrix)]) {
    fail("both QUADOBJ and QMATRIX given");
  }
  if (section_ == Section::kQmatrix && seen_[static_cast<int>(Section::kQuadobj)]) {
    fail("both QUADOBJ and QMATRIX given");
  }
  // Free MPS allows "OBJSENSE MAX" on the header line itself.
  if (section_ == Section::kObjsense && tokens.size() >= 2) parse_objsense(tokens[1]);
}

void QpsParser::require_seen(Section needed, const char* name) {
  if (!seen_[static_cast<int>(needed)]) fail(std::string("must follow ") + name);
}

void QpsParser::parse_data(const std::vector<std::string_view>& tokens) {
  switch (section_) {
    case Section::kNone:
    case Section::kName:
      field_.clear();
      fail("data line outside a section");
    case Section::kObjsense:
      if (tokens.size() != 1) fail("expected MIN or MAX");
      parse_objsense(tokens[0]);
      break;
    case Section::kRows:
      parse_row(tokens);
      break;
    case Section::kColumns:
      parse_column(tokens);
      break;
    case Section::kRhs:
      parse_rhs_or_range(tokens, false);
      break;
    case Section::kRanges:
      parse_rhs_or_range(tokens, true);
      break;
    case Section::kBounds:
      parse_bound(tokens);
      break;
    case Section::kQuadobj:
      parse_quadratic(tokens, true);
      break;
    case Section::kQmatrix:
      parse_quadratic(tokens, false);
      break;
    case Section::kEnd:
      break;
  }
}

void QpsParser::parse_objsense(std::string_view sense) {
  field_ = "OBJSENSE";
  if (sense == "MIN" || sense == "MINIMIZE") return;
  if (sense == "MAX" || sense == "MAXIMIZE") fail("maximization is not supported");
  fail("expected MIN or MAX, got '" + std::string(sense) + "'");
}

void QpsParser::parse_row(const std::vector<std::string_view>& tokens) {
  field_ = "ROWS";
  if (tokens.size() != 2) fail("expected 'TYPE NAME'");
  const std::string_view type = tokens[0];
  if (type.size() != 1 || std::string_view("NELG").find(type[0]) == std::string_view::npos) {
    fail("unknown row type '" + std::string(type) + "'");
  }
  const std::string name(tokens[1]);
  if (name == objective_name_ || row_lookup_.count(name) != 0) {
    fail("duplicate row name '" + name + "'");
  }
  // The first N row is the objective; later ones are free rows.
  if (type[0] == 'N' && objective_name_.empty()) {
    objective_name_ = name;
    return;
  }
  row_lookup_.emplace(name, static_cast<int>(rows_.size()));
  row_names_.push_back(name);
  RowData row;
  row.type = type[0];
  rows_.push_back(row);
}

void QpsParser::parse_column(const std::vector<std::string_view>& tokens) {
  field_ = "COLUMNS";
  if (tokens.size() >= 2 && tokens[1] == "'MARKER'") fail("integer markers are not supported");
  if (tokens.size() != 3 && tokens.size() != 5) fail("expected 'COLUMN ROW VALUE [ROW VALUE]'");
  const std::string name(tokens[0]);
  auto found = col_lookup_.find(name);
  int col = 0;
  if (found == col_lookup_.end()) {
    col = static_cast<int>(col_names_.size());
    col_lookup_.emplace(name, col);
    col_names_.push_back(name);
    q_.push_back(0.0);
    bounds_.emplace_back();
  } else {
    col = found->second;
  }
  for (std::size_t k = 1; k + 1 < tokens.size(); k += 2) {
    const int row = row_index(tokens[k]);
    if (row == -2) fail("unknown row '" + std::string(tokens[k]) + "'");
    const double value = number(tokens[k + 1]);
    if (!std::isfinite(value)) fail("coefficient must be finite");
    if (row == -1) {
      q_[static_cast<std::size_t>(col)] += value;
    } else {
      a_entries_.emplace_back(row, col, value);
    }
  }
}

void QpsParser::parse_rhs_or_range(const std::vector<std::string_view>& tokens,
                                   bool is_range) {
  field_ = is_range ? "RANGES" : "RHS";
  const std::size_t n = tokens.size();
  if (n < 2 || n > 5) fail("expected '[SET] ROW VALUE [ROW VALUE]'");
  // An odd count means the optional set name leads.
  std::size_t first = 0;
  if (n % 2 == 1) {
    check_set_name(is_range ? range_set_ : rhs_set_, tokens[0], field_.c_str());
    first = 1;
  }
  for (std::size_t k = first; k + 1 < n; k += 2) {
    const int row = row_index(tokens[k]);
    if (row == -2) fail("unknown row '" + std::string(tokens[k]) + "'");
    const double value = mps_number(tokens[k + 1]);
    if (row == -1) {
      if (is_range) continue;  // a range on the objective means nothing
      if (has_objective_rhs_) fail("duplicate entry for the objective row");
      if (!std::isfinite(value)) fail("objective constant must be finite");
      objective_rhs_ = value;
      has_objective_rhs_ = true;
      continue;
    }
    RowData& data = rows_[static_cast<std::size_t>(row)];
    bool& seen = is_range ? data.has_range : data.has_rhs;
    if (seen) fail("duplicate entry for row '" + std::string(tokens[k]) + "'");
    seen = true;
    (is_range ? data.range : data.rhs) = value;
  }
}

void QpsParser::parse_bound(const std::vector<std::string_view>& tokens) {
  field_ = "BOUNDS";
  if (tokens.empty()) fail("empty bound");
  const std::string_view type = tokens[0];
  const bool valueless = type == "FR" || type == "MI" || type == "PL";
  const bool valued = type == "LO" || type == "UP" || type == "FX";
  if (type == "BV" || type == "LI" || type == "UI" || type == "SC") {
    fail("integer bound type '" + std::string(type) + "' is not supported");
  }
  if (!valueless && !valued) fail("unknown bound type '" + std::string(type) + "'");
  // TYPE [SET] COLUMN [VALUE]
  const std::size_t plain = valued ? 3 : 2;
  if (tokens.size() != plain && tokens.size() != plain + 1) {
    fail(valued ? "expected 'TYPE [SET] COLUMN VALUE'" : "expected 'TYPE [SET] COLUMN'");
  }
  const bool has_set = tokens.size() == plain + 1;
  if (has_set) check_set_name(bound_set_, tokens[1], "BOUNDS");
  const std::string_view col_name = tokens[has_set ? 2 : 1];
  const int col = column_index(col_name);
  if (col < 0) fail("unknown column '" + std::string(col_name) + "'");
  ColumnBounds& b = bounds_[static_cast<std::size_t>(col)];
  const double value = valued ? mps_number(tokens.back()) : 0.0;
  if (type == "FR") {
    b.lower = -kInf;
    b.upper = kInf;
    b.lower_set = true;
  } else if (type == "MI") {
    b.lower = -kInf;
    b.lower_set = true;
  } else if (type == "PL") {
    b.upper = kInf;
  } else if (type == "LO") {
    b.lower = value;
    b.lower_set = true;
  } else if (type == "FX") {
    b.lower = b.upper = value;
    b.lower_set = true;
  } else {  // UP
    b.upper = value;
    // CPLEX convention: a negative upper bound over the default lower bound 0 would be
    // infeasible, so the lower bound becomes -inf instead.
    if (value < 0.0 && !b.lower_set && b.lower == 0.0) b.lower = -kInf;
  }
}

void QpsParser::parse_quadratic(const std::vector<std::string_view>& tokens, bool mirror) {
  field_ = mirror ? "QUADOBJ" : "QMATRIX";
  if (tokens.size() != 3) fail("expected 'COLUMN COLUMN VALUE'");
  const int a = column_index(tokens[0]);
  if (a < 0) fail("unknown column '" + std::string(tokens[0]) + "'");
  const int b = column_index(tokens[1]);
  if (b < 0) fail("unknown column '" + std::string(tokens[1]) + "'");
  const double value = number(tokens[2]);
  if (!std::isfinite(value)) fail("coefficient must be finite");
  p_entries_.emplace_back(a, b, value);
  if (mirror && a != b) p_entries_.emplace_back(b, a, value);
}

double QpsParser::number(std::string_view token) const {
  double value = 0.0;
  if (!parse_number(token, value)) fail("bad number '" + std::string(token) + "'");
  return value;
}

double QpsParser::mps_number(std::string_view token) const {
  const double value = number(token);
  if (is_pos_inf(value)) return kInf;
  if (is_neg_inf(value)) return -kInf;
  return value;
}

int QpsParser::column_index(std::string_view name) const {
  const auto found = col_lookup_.find(std::string(name));
  return found == col_lookup_.end() ? -1 : found->second;
}

int QpsParser::row_index(std::string_view name) const {
  if (!objective_name_.empty() && name == objective_name_) return -1;
  const auto found = row_lookup_.find(std::string(name));
  return found == row_lookup_.end() ? -2 : found->second;
}

// Only one RHS / RANGES / BOUNDS vector is supported; silently mixing sets would be wrong.
void QpsParser::check_set_name(std::string& set, std::string_view token, const char* what) {
  if (set.empty()) {
    set = std::string(token);
  } else if (set != token) {
    fail(std::string("more than one ") + what + " set ('" + set + "', '" + std::string(token) +
         "')");
  }
}

SparseQP QpsParser::finish() const {
  const int n = static_cast<int>(col_names_.size());
  const int m = static_cast<int>(rows_.size());
  SparseQP qp;
  qp.q = Eigen::Map<const Vector>(q_.data(), n);
  qp.constant = has_objective_rhs_ ? -objective_rhs_ : 0.0;
  qp.P.resize(n, n);
  qp.P.setFromTriplets(p_entries_.begin(), p_entries_.end());
  qp.P.makeCompressed();
  qp.A.resize(m, n);
  qp.A.setFromTriplets(a_entries_.begin(), a_entries_.end());
  qp.A.makeCompressed();
  qp.row_lower.resize(m);
  qp.row_upper.resize(m);
  for (int i = 0; i < m; ++i) {
    const RowData& r = rows_[static_cast<std::size_t>(i)];
    const double width = std::abs(r.range);
    double lo = r.rhs, up = r.rhs;
    switch (r.type) {
      case 'N':
        lo = -kInf;
        up = kInf;
        break;
      case 'L':
        lo = r.has_range ? r.rhs - width : -kInf;
        break;
      case 'G':
        up = r.has_range ? r.rhs + width : kInf;
        break;
      default:  // 'E': the sign of R says which side the range extends to
        if (r.has_range && r.range > 0.0) up = r.rhs + width;
        if (r.has_range && r.range < 0.0) lo = r.rhs - width;
        break;
    }
    qp.row_lower[i] = lo;
    qp.row_upper[i] = up;
  }
  qp.var_lower.resize(n);
  qp.var_upper.resize(n);
  for (int j = 0; j < n; ++j) {
    qp.var_lower[j] = bounds_[static_cast<std::size_t>(j)].lower;
    qp.var_upper[j] = bounds_[static_cast<std::size_t>(j)].upper;
  }
  qp.var_names = col_names_;
  qp.row_names = row_names_;
  return qp;
}

}  // namespace

void write_qps(const SparseQP& qp, std::ostream& out, const std::string& name) {
  check_sizes(qp);
  check_values(qp);
  if (qp.P.nonZeros() > 0) check_symmetric(qp.P);
  if (has_whitespace(name)) throw InvalidInputError("name", "'" + name + "' contains whitespace");
  const std::vector<std::string> var_names =
      make_names(qp.var_names, qp.q.size(), "C", "qp.var_names", false);
  const std::vector<std::string> row_names =
      make_names(qp.row_names, qp.A.rows(), "R", "qp.row_names", true);

  std::vector<RowEncoding> rows;
  rows.reserve(row_names.size());
  for (Eigen::Index i = 0; i < qp.A.rows(); ++i) {
    rows.push_back(encode_row(qp.row_lower[i], qp.row_upper[i]));
  }

  out << "NAME";
  if (!name.empty()) out << ' ' << name;
  out << '\n';
  write_rows(out, rows, row_names);
  write_columns(out, qp, var_names, row_names);
  write_rhs_and_ranges(out, qp, rows, row_names);
  write_bounds(out, qp, var_names);
  write_quadobj(out, qp, var_names);
  out << "ENDATA\n";
}

void write_qps_file(const SparseQP& qp, const std::string& path, const std::string& name) {
  std::ofstream out(path);
  if (!out) throw InvalidInputError(path, "cannot open file for writing");
  write_qps(qp, out, name);
  out.flush();
  if (!out) throw InvalidInputError(path, "write failed");
}

SparseQP read_qps(std::istream& in, const std::string& source_name) {
  return QpsParser(source_name).parse(in);
}

SparseQP read_qps_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ParseError(path, 0, "", "cannot open file");
  return read_qps(in, path);
}

}  // namespace turboadmm
