#pragma once
// A run of consecutive steps [first, first + count) (0-based step indices, step t + 1 of the
// horizon): the pair copies in the consensus, stored and stepped run by run. Plain data, no
// library headers (the vector kernels' AVX2 unit includes it).

namespace turboadmm {

struct StepRun {
  int first = 0;
  int count = 0;
};

}  // namespace turboadmm
