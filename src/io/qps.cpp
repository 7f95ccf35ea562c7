// QPS export: the Maros–Mészáros extension of free MPS (see qps.hpp and qps_conventions.hpp).

#include "turboadmm/io/qps.hpp"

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

}  // namespace turboadmm
