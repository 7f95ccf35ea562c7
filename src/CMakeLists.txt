configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/turboadmm/version.hpp)

add_library(turboadmm SHARED
  problem/status.cpp
  problem/obstacle.cpp
  problem/polygon.cpp
  problem/validate.cpp
  problem/trajectory.cpp
  problem/parameters.cpp
  problem/between_samples.cpp
  mpc/mpc_simulation.cpp
  mpc/warm_start.cpp
  problem/diagnostics.cpp
  problem/reachability.cpp
  problem/near_pairs.cpp
  scenarios/crossing.cpp
  scenarios/families.cpp
  convexification/linearization.cpp
  backends/registry.cpp
  backends/centralized/centralized_qp.cpp
  backends/centralized/kkt.cpp
  backends/centralized/centralized_backend.cpp
  backends/centralized/osqp_backend.cpp
  backends/centralized/proxqp_backend.cpp
  backends/centralized/piqp_backend.cpp
  backends/centralized/qpoases_backend.cpp
  backends/centralized/hpipm_backend.cpp
  backends/centralized/mosek_api.cpp
  backends/centralized/mosek_backend.cpp
  backends/admm/riccati.cpp
  backends/admm/agent_qp.cpp
  backends/admm/working_set_maps.cpp
  backends/admm/updatable_cholesky.cpp
  backends/admm/consensus.cpp
  backends/admm/admm_settings.cpp
  backends/admm/admm_engine.cpp
  backends/admm/admm_backend.cpp
  sqp/sqp_solver.cpp
  solver/solver.cpp
  nonconvex_admm/anderson.cpp
  nonconvex_admm/nonconvex_admm.cpp
  nonconvex_admm/polish.cpp
  sqp/solution_check.cpp
  sqp/outer_loop_common.cpp
  io/scenario_json.cpp
  io/scenario_writer.cpp
  io/json_locator.cpp
  io/qps.cpp
  io/report.cpp
  common/vector_kernels.cpp
  common/spd_inverse.cpp
)
add_library(turboadmm::turboadmm ALIAS turboadmm)
# The public headers are C++17 (std::optional in AgentModel): consumers of the exported target
# compile with at least that (clang 14 defaults to C++14).
target_compile_features(turboadmm PUBLIC cxx_std_17)
# The AVX2 + FMA kernel set (common/vector_kernels.hpp), picked at run time where the processor
# has it: only this file is compiled with those instructions allowed.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mavx2 -mfma" TURBOADMM_COMPILER_HAS_AVX2)
if(TURBOADMM_COMPILER_HAS_AVX2 AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(turboadmm PRIVATE common/vector_kernels_avx2.cpp)
  set_source_files_properties(common/vector_kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  target_compile_definitions(turboadmm PRIVATE TURBOADMM_AVX2_KERNELS)
endif()
target_include_directories(turboadmm
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(turboadmm
  PUBLIC Eigen3::Eigen
  PRIVATE turboadmm_osqp turboadmm_hpipm turboadmm_qpoases $<BUILD_INTERFACE:turboadmm_piqp> OpenMP::OpenMP_CXX proxsuite::proxsuite nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
target_compile_options(turboadmm PRIVATE -Wall -Wextra -Wpedantic)
# With -fopenmp Eigen would run its own OpenMP threads inside large products (condensing in
# setup): our parallelism is over agents, under the caller's thread setting, and nowhere else.
target_compile_definitions(turboadmm PRIVATE EIGEN_DONT_PARALLELIZE)
if(TURBOADMM_MOSEK_WHEEL_LIBRARY)
  target_compile_definitions(turboadmm PRIVATE TURBOADMM_MOSEK_WHEEL_LIBRARY="${TURBOADMM_MOSEK_WHEEL_LIBRARY}")
endif()
if(TURBOADMM_SANITIZE)
  # A sanitized library needs the sanitizer runtime in every program linking it (install consumer).
  target_link_options(turboadmm INTERFACE -fsanitize=${TURBOADMM_SANITIZE})
endif()
set_target_properties(turboadmm PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  BUILD_RPATH "${TURBOADMM_SOLVER_RPATH}"
  INSTALL_RPATH "${TURBOADMM_SOLVER_RPATH}")
