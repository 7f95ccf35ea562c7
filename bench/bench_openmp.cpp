// Fork/join and barrier cost of OpenMP on this machine (docs/design.md §5 says 3–20 µs): the
// reason TurboADMM keeps one parallel region around its whole loop.
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <vector>

int main() {
  const int reps = 20000;
  for (int threads : {1, 2}) {
    std::vector<double> sink(64, 0.0);
    double t0 = omp_get_wtime();
    for (int r = 0; r < reps; ++r) {
#pragma omp parallel num_threads(threads)
      sink[omp_get_thread_num() * 8] += 1.0;
    }
    const double fork_join = (omp_get_wtime() - t0) / reps;
    t0 = omp_get_wtime();
#pragma omp parallel num_threads(threads)
    for (int r = 0; r < reps; ++r) {
#pragma omp barrier
      sink[omp_get_thread_num() * 8] += 1.0;
    }
    const double barrier = (omp_get_wtime() - t0) / reps;
    std::printf("threads %d: fork/join %.2f us, barrier inside one region %.2f us\n", threads, 1e6 * fork_join,
                1e6 * barrier);
  }
  return 0;
}
