find_package(GTest REQUIRED)
include(GoogleTest)

set(TURBOADMM_TESTS
  test_validation
  test_qp_assembly
  test_linearization
  test_sqp
  test_qps
  test_scenario_json
)
foreach(name ${TURBOADMM_TESTS})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE turboadmm::turboadmm GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
