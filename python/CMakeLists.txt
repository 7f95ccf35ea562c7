# The Python extension turboadmm._core and the core library beside it in the wheel's
# turboadmm/ folder. The solver libraries stay in their wheels, reached by RPATHs relative to
# $ORIGIN: the wheel works in any environment that holds the pinned solver wheels.
find_package(pybind11 2.12 CONFIG REQUIRED)

pybind11_add_module(_core MODULE
  src/module.cpp
  src/bind_errors.cpp
  src/bind_problem.cpp
  src/bind_obstacles.cpp
  src/bind_solver.cpp
  src/bind_mpc.cpp
  src/agent_views.cpp)
target_link_libraries(_core PRIVATE turboadmm::turboadmm)
target_compile_options(_core PRIVATE -Wall -Wextra)

# `folder` as seen from site-packages/turboadmm/, the wheels being siblings of turboadmm/ in
# site-packages: e.g. .../site-packages/casadi → $ORIGIN/../casadi.
function(turboadmm_origin_relative out folder)
  foreach(site ${TURBOADMM_WHEEL_SITES})
    file(RELATIVE_PATH relative ${site} ${folder})
    if(NOT relative MATCHES "^\\.\\.")
      set(${out} "$ORIGIN/../${relative}" PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "${folder} is in none of the site-packages folders ${TURBOADMM_WHEEL_SITES}: "
    "an installed wheel could not find it")
endfunction()

set(turboadmm_wheel_rpath)
foreach(folder ${TURBOADMM_SOLVER_RPATH})
  turboadmm_origin_relative(relative ${folder})
  list(APPEND turboadmm_wheel_rpath ${relative})
endforeach()
list(APPEND turboadmm_wheel_rpath "$ORIGIN/../mosek")  # optional: the [mosek] extra's wheel (dlopen)
set_target_properties(turboadmm PROPERTIES INSTALL_RPATH "${turboadmm_wheel_rpath}")
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN")
message(STATUS "RPATH of the installed libturboadmm: ${turboadmm_wheel_rpath}")

# A wheel cannot hold the libturboadmm.so.X → .so links: one unversioned file.
set_property(TARGET turboadmm PROPERTY VERSION)
set_property(TARGET turboadmm PROPERTY SOVERSION)

install(TARGETS _core turboadmm LIBRARY DESTINATION turboadmm)
