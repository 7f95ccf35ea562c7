find_package(GTest REQUIRED)
include(GoogleTest)

set(TURBOADMM_TESTS
  test_validation
  test_qp_assembly
  test_linearization
  test_sqp
  test_qps
  test_scenario_json
  test_scenario_hardening
  test_scenario_v2
  test_scenario_obstacles
  test_solution_gate
  test_riccati
  test_admm
  test_hpipm
  test_registry
  test_families
  test_nonconvex_admm
  test_mosek
  test_elastic
  test_allocation
  test_reachability
  test_trajectory_measures
  test_parameters
  test_mpc
  test_observer
  test_between_samples
  test_warm_start
  test_radii
  test_obstacles_admm
  test_obstacles
  test_obstacles_centralized
)
# What tests (and fuzz targets) need that the installed library does not ship: the QPS reader.
add_library(turboadmm_test_support STATIC support/qps_reader.cpp)
target_include_directories(turboadmm_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(turboadmm_test_support PUBLIC turboadmm::turboadmm)
target_compile_options(turboadmm_test_support PRIVATE -Wall -Wextra -Wpedantic)

foreach(name ${TURBOADMM_TESTS})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE turboadmm_test_support GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()

target_link_libraries(test_nonconvex_admm PRIVATE OpenMP::OpenMP_CXX)  # omp_get_num_procs
# The example scenario files it reads and solves.
target_compile_definitions(test_scenario_v2 PRIVATE TURBOADMM_EXAMPLE_SCENARIOS="${PROJECT_SOURCE_DIR}/examples/scenarios")

# Anderson acceleration is internal (src/nonconvex_admm): its test includes the header and links
# the library, which exports it.
add_executable(test_anderson test_anderson.cpp)
target_include_directories(test_anderson PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_anderson PRIVATE turboadmm::turboadmm GTest::gtest_main)
target_compile_options(test_anderson PRIVATE -Wall -Wextra -Wpedantic)
gtest_discover_tests(test_anderson DISCOVERY_TIMEOUT 60)
add_executable(test_dense_factors test_dense_factors.cpp)
target_include_directories(test_dense_factors PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_dense_factors PRIVATE turboadmm::turboadmm GTest::gtest_main)
target_compile_options(test_dense_factors PRIVATE -Wall -Wextra -Wpedantic)
gtest_discover_tests(test_dense_factors DISCOVERY_TIMEOUT 60)
add_executable(test_polish_dual test_polish_dual.cpp)
target_include_directories(test_polish_dual PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_polish_dual PRIVATE turboadmm::turboadmm GTest::gtest_main)
target_compile_options(test_polish_dual PRIVATE -Wall -Wextra -Wpedantic)
gtest_discover_tests(test_polish_dual DISCOVERY_TIMEOUT 60)

# The vector kernels are internal (src/common): the test includes their header and links the library.
add_executable(test_vector_kernels test_vector_kernels.cpp)
target_include_directories(test_vector_kernels PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_vector_kernels PRIVATE turboadmm::turboadmm GTest::gtest_main)
target_compile_options(test_vector_kernels PRIVATE -Wall -Wextra -Wpedantic)
gtest_discover_tests(test_vector_kernels DISCOVERY_TIMEOUT 60)

# The thread team is internal (src/common): its test compiles the header directly.
add_executable(test_iteration_team test_iteration_team.cpp)
target_include_directories(test_iteration_team PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_iteration_team PRIVATE GTest::gtest_main OpenMP::OpenMP_CXX)
target_compile_options(test_iteration_team PRIVATE -Wall -Wextra -Wpedantic)
# Serial: the solo rule's tests time the team, which another test on the second core would disturb.
gtest_discover_tests(test_iteration_team DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)

if(TARGET turboadmm_cli)
  add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:turboadmm_cli> ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
endif()
add_test(NAME install_consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer_work)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 300)
if(TARGET turboadmm_cli)  # one version: CMakeLists.txt, the installed CLI, CMake package and header
  add_test(NAME version
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/version_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/version_work)
endif()

# The near-pair grid is internal (src/problem): its test includes the header and links the library.
add_executable(test_near_pairs test_near_pairs.cpp)
target_include_directories(test_near_pairs PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(test_near_pairs PRIVATE turboadmm::turboadmm GTest::gtest_main)
target_compile_options(test_near_pairs PRIVATE -Wall -Wextra -Wpedantic)
gtest_discover_tests(test_near_pairs DISCOVERY_TIMEOUT 60)
