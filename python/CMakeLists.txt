# The Python extension turboadmm._core and the core library beside it in the wheel's
# turboadmm/ folder. Solver libraries stay in their wheels, reached by absolute RPATH.
find_package(pybind11 2.12 CONFIG REQUIRED)

pybind11_add_module(_core MODULE
  src/module.cpp
  src/bind_errors.cpp
  src/bind_problem.cpp
  src/bind_solver.cpp
  src/agent_views.cpp)
target_link_libraries(_core PRIVATE turboadmm::turboadmm)
target_compile_options(_core PRIVATE -Wall -Wextra)
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN;${TURBOADMM_SOLVER_RPATH}")

# A wheel cannot hold the libturboadmm.so.X → .so links: one unversioned file.
set_property(TARGET turboadmm PROPERTY VERSION)
set_property(TARGET turboadmm PROPERTY SOVERSION)

install(TARGETS _core turboadmm LIBRARY DESTINATION turboadmm)
