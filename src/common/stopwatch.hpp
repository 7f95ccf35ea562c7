#pragma once
// Wall-clock timing for the info structs (steady clock: immune to clock changes).
#include <chrono>

namespace turboadmm::detail {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace turboadmm::detail
