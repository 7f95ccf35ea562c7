// QPS import for tests and fuzzing (see qps_reader.hpp). Reader extensions: QMATRIX (the
// full matrix, not mirrored) and OBJSENSE MIN.

#include "qps_reader.hpp"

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

#include "io/qps_conventions.hpp"

namespace turboadmm {
namespace {

using namespace qps;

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

SparseQP read_qps(std::istream& in, const std::string& source_name) {
  return QpsParser(source_name).parse(in);
}

SparseQP read_qps_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ParseError(path, 0, "", "cannot open file");
  return read_qps(in, path);
}

}  // namespace turboadmm
