#pragma once
// QPS reader: reads back what write_qps writes (and QMATRIX, OBJSENSE MIN), so that tests
// can re-solve an exported QP. Not part of the installed library: tests and fuzz targets only.

#include <iosfwd>
#include <string>

#include "turboadmm/io/qps.hpp"

namespace turboadmm {

// Throws ParseError with file and line on malformed input.
SparseQP read_qps(std::istream& in, const std::string& source_name = "");
SparseQP read_qps_file(const std::string& path);

}  // namespace turboadmm
