// libFuzzer target: the QPS reader (tests/support). Malformed input throws ParseError; an
// accepted file gives a QP whose sizes agree with each other, and one that the library's
// writer accepts reads back identical (the writer may refuse what QPS allows but our QPs
// never have: an asymmetric QMATRIX, lower > upper).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "qps_reader.hpp"
#include "turboadmm/errors.hpp"
#include "turboadmm/io/qps.hpp"

namespace {

using turboadmm::SparseQP;

[[noreturn]] void defect(const char* what) {
  std::fprintf(stderr, "fuzz_qps: %s\n", what);
  std::abort();
}

bool consistent(const SparseQP& qp) {
  const auto n = qp.q.size();
  return qp.P.rows() == n && qp.P.cols() == n && qp.A.cols() == n && qp.var_lower.size() == n &&
         qp.var_upper.size() == n && qp.row_lower.size() == qp.A.rows() && qp.row_upper.size() == qp.A.rows() &&
         static_cast<long>(qp.var_names.size()) == n && static_cast<long>(qp.row_names.size()) == qp.A.rows();
}

bool identical(const turboadmm::SparseMatrix& a, const turboadmm::SparseMatrix& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  return turboadmm::Matrix(a) == turboadmm::Matrix(b);  // exact; QPs from 8 kB inputs are small
}

bool identical(const SparseQP& a, const SparseQP& b) {
  return identical(a.P, b.P) && identical(a.A, b.A) && a.q == b.q && a.constant == b.constant &&
         a.row_lower == b.row_lower && a.row_upper == b.row_upper && a.var_lower == b.var_lower &&
         a.var_upper == b.var_upper && a.var_names == b.var_names && a.row_names == b.row_names;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  SparseQP qp;
  try {
    qp = turboadmm::read_qps(in, "fuzz.qps");
  } catch (const turboadmm::ParseError&) {
    return 0;
  }
  if (!consistent(qp)) defect("sizes of an accepted QP disagree");
  std::ostringstream written;
  try {
    turboadmm::write_qps(qp, written);
  } catch (const turboadmm::InvalidInputError&) {
    return 0;
  }
  std::istringstream again(written.str());
  if (!identical(qp, turboadmm::read_qps(again, "written.qps"))) defect("write + read does not give the same QP");
  return 0;
}
