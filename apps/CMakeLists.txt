find_package(CLI11 REQUIRED)
add_executable(turboadmm_cli turboadmm_cli.cpp)
set_target_properties(turboadmm_cli PROPERTIES OUTPUT_NAME turboadmm
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};${TURBOADMM_SOLVER_RPATH}")
target_link_libraries(turboadmm_cli PRIVATE turboadmm::turboadmm CLI11::CLI11)
target_compile_options(turboadmm_cli PRIVATE -Wall -Wextra)
