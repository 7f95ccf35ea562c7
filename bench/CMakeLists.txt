find_package(CLI11 REQUIRED)
add_executable(bench_sqp bench_sqp.cpp)
target_link_libraries(bench_sqp PRIVATE turboadmm::turboadmm CLI11::CLI11)
