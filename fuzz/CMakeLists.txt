# libFuzzer targets (clang only; scripts/fuzz.sh configures build-fuzz with
# TURBOADMM_BUILD_FUZZ=ON, which instruments the whole library with
# -fsanitize=fuzzer-no-link,address,undefined, see the top-level CMakeLists.txt).
if(NOT TARGET turboadmm_test_support)
  # The QPS reader lives with the tests; the fuzz build has no GoogleTest.
  add_library(turboadmm_test_support STATIC ${PROJECT_SOURCE_DIR}/tests/support/qps_reader.cpp)
  target_include_directories(turboadmm_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests/support
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(turboadmm_test_support PUBLIC turboadmm::turboadmm)
endif()

foreach(name fuzz_scenario fuzz_solver_spec fuzz_qps)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE turboadmm_test_support)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
