#pragma once
// QPS conventions shared by the writer (src/io/qps.cpp) and the reader that checks it
// (tests/support/qps_reader.cpp):
//  * Values with |v| >= 1e30 in RHS, RANGES and BOUNDS mean infinity, as in most MPS
//    tools; the writer treats such bounds as infinite too, so both sides agree.
//  * Numbers are written in the shortest form that reads back to the same double and
//    parsed independently of the C locale.

#include <limits>

// std::to_chars/from_chars for double arrived late in some standard libraries (libc++).
#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L && \
    !defined(TURBOADMM_QPS_PORTABLE_NUMBERS)
#define TURBOADMM_QPS_CHARCONV 1
#else
#define TURBOADMM_QPS_CHARCONV 0
#endif

namespace turboadmm::qps {

constexpr double kInf = std::numeric_limits<double>::infinity();
// MPS files conventionally spell infinity as 1e30 (or more).
constexpr double kMpsInfinity = 1e30;
constexpr const char* kObjectiveName = "OBJ";

inline bool is_neg_inf(double v) { return v <= -kMpsInfinity; }
inline bool is_pos_inf(double v) { return v >= kMpsInfinity; }

}  // namespace turboadmm::qps
