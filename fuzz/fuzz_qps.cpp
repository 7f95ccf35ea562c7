// libFuzzer target: the QPS reader (tests/support). Malformed input throws ParseError;
// an accepted file gives a QP whose sizes agree with each other.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "qps_reader.hpp"
#include "turboadmm/errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const turboadmm::SparseQP qp = turboadmm::read_qps(in, "fuzz.qps");
    const auto n = qp.q.size();
    const bool consistent = qp.P.rows() == n && qp.P.cols() == n && qp.A.cols() == n &&
                            qp.var_lower.size() == n && qp.var_upper.size() == n &&
                            qp.row_lower.size() == qp.A.rows() && qp.row_upper.size() == qp.A.rows() &&
                            static_cast<long>(qp.var_names.size()) == n &&
                            static_cast<long>(qp.row_names.size()) == qp.A.rows();
    if (!consistent) std::abort();
  } catch (const turboadmm::ParseError&) {
  }
  return 0;
}
