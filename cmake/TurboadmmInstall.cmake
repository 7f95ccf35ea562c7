# Install rules and the exported CMake package: find_package(turboadmm) gives turboadmm::turboadmm.
include(CMakePackageConfigHelpers)

install(TARGETS turboadmm EXPORT turboadmmTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/turboadmm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/turboadmm/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/turboadmm)
if(TARGET turboadmm_cli)
  install(TARGETS turboadmm_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/turboadmm)
install(EXPORT turboadmmTargets NAMESPACE turboadmm:: DESTINATION ${config_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/turboadmmConfig.cmake.in
  ${PROJECT_BINARY_DIR}/turboadmmConfig.cmake INSTALL_DESTINATION ${config_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/turboadmmConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/turboadmmConfig.cmake ${PROJECT_BINARY_DIR}/turboadmmConfigVersion.cmake
  DESTINATION ${config_dir})
