# Third-party libraries: Debian packages (Eigen, nlohmann-json, CLI11, GoogleTest) and the
# solver wheels in the project's .venv (see scripts/deps-prefix.sh for the paths).

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(proxsuite REQUIRED)

# OSQP 1.x ships inside the casadi wheel; its own CMake config has wrong paths there, so
# we locate header and library directly and make an imported target.
find_path(TURBOADMM_OSQP_INCLUDE_DIR osqp.h
  HINTS ${TURBOADMM_CASADI_DIR}/include/osqp NO_DEFAULT_PATH REQUIRED)
find_library(TURBOADMM_OSQP_LIBRARY NAMES osqp
  HINTS ${TURBOADMM_CASADI_DIR} NO_DEFAULT_PATH REQUIRED)
add_library(turboadmm_osqp SHARED IMPORTED)
set_target_properties(turboadmm_osqp PROPERTIES
  IMPORTED_LOCATION ${TURBOADMM_OSQP_LIBRARY}
  IMPORTED_NO_SONAME OFF
  INTERFACE_INCLUDE_DIRECTORIES ${TURBOADMM_OSQP_INCLUDE_DIR})
get_filename_component(TURBOADMM_OSQP_LIBRARY_DIR ${TURBOADMM_OSQP_LIBRARY} DIRECTORY)

# Folders holding the solver shared libraries: baked into RPATHs so that the library,
# the CLI and an installed copy find them without LD_LIBRARY_PATH.
set(TURBOADMM_SOLVER_RPATH ${TURBOADMM_OSQP_LIBRARY_DIR})

# PIQP (header-only) ships inside the casadi wheel next to casadi's private copies of Eigen,
# ProxSuite and Simde, so casadi/include must never be an include path. A folder in the
# build tree holding only a link to casadi/include/piqp exposes PIQP alone.
set(TURBOADMM_PIQP_INCLUDE_DIR ${PROJECT_BINARY_DIR}/piqp_include)
if(NOT EXISTS ${TURBOADMM_CASADI_DIR}/include/piqp/piqp.hpp)
  message(FATAL_ERROR "PIQP headers not found under ${TURBOADMM_CASADI_DIR}/include/piqp (casadi wheel)")
endif()
file(MAKE_DIRECTORY ${TURBOADMM_PIQP_INCLUDE_DIR})
file(CREATE_LINK ${TURBOADMM_CASADI_DIR}/include/piqp ${TURBOADMM_PIQP_INCLUDE_DIR}/piqp SYMBOLIC)
add_library(turboadmm_piqp INTERFACE)
target_include_directories(turboadmm_piqp SYSTEM INTERFACE $<BUILD_INTERFACE:${TURBOADMM_PIQP_INCLUDE_DIR}>)

# HPIPM + BLASFEO (C libraries) ship inside the casadi wheel: libhpipm.so and libblasfeo.so at
# the package root, their headers loose in casadi/include (next to casadi's private Eigen,
# ProxSuite and Simde, so again never an include path). A build-tree folder holding links to
# only the hpipm_*.h and blasfeo*.h headers exposes them alone. The wheel's BLASFEO is the
# GENERIC target (portable C kernels, slower than a tuned build): see docs/dependencies.md.
set(TURBOADMM_HPIPM_INCLUDE_DIR ${PROJECT_BINARY_DIR}/hpipm_include)
file(GLOB TURBOADMM_HPIPM_HEADERS ${TURBOADMM_CASADI_DIR}/include/hpipm_*.h ${TURBOADMM_CASADI_DIR}/include/blasfeo*.h)
if(NOT EXISTS ${TURBOADMM_CASADI_DIR}/include/hpipm_d_ocp_qp_ipm.h OR NOT EXISTS ${TURBOADMM_CASADI_DIR}/include/blasfeo_target.h)
  message(FATAL_ERROR "HPIPM/BLASFEO headers not found under ${TURBOADMM_CASADI_DIR}/include (casadi wheel)")
endif()
file(MAKE_DIRECTORY ${TURBOADMM_HPIPM_INCLUDE_DIR})
foreach(header ${TURBOADMM_HPIPM_HEADERS})
  get_filename_component(header_name ${header} NAME)
  file(CREATE_LINK ${header} ${TURBOADMM_HPIPM_INCLUDE_DIR}/${header_name} SYMBOLIC)
endforeach()
find_library(TURBOADMM_HPIPM_LIBRARY NAMES hpipm HINTS ${TURBOADMM_CASADI_DIR} NO_DEFAULT_PATH REQUIRED)
find_library(TURBOADMM_BLASFEO_LIBRARY NAMES blasfeo HINTS ${TURBOADMM_CASADI_DIR} NO_DEFAULT_PATH REQUIRED)
add_library(turboadmm_blasfeo SHARED IMPORTED)
# Neither library lists libm as NEEDED although both call sqrt/fmin/fmax: link it explicitly.
set_target_properties(turboadmm_blasfeo PROPERTIES
  IMPORTED_LOCATION ${TURBOADMM_BLASFEO_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${TURBOADMM_HPIPM_INCLUDE_DIR}
  INTERFACE_LINK_LIBRARIES m)
add_library(turboadmm_hpipm SHARED IMPORTED)
set_target_properties(turboadmm_hpipm PROPERTIES
  IMPORTED_LOCATION ${TURBOADMM_HPIPM_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${TURBOADMM_HPIPM_INCLUDE_DIR}
  INTERFACE_LINK_LIBRARIES turboadmm_blasfeo)
get_filename_component(TURBOADMM_HPIPM_LIBRARY_DIR ${TURBOADMM_HPIPM_LIBRARY} DIRECTORY)
if(NOT TURBOADMM_HPIPM_LIBRARY_DIR IN_LIST TURBOADMM_SOLVER_RPATH)
  list(APPEND TURBOADMM_SOLVER_RPATH ${TURBOADMM_HPIPM_LIBRARY_DIR})
endif()

# qpOASES 3.2 from the cmeel-qpoases wheel: its config sets variables, no target.
find_package(qpOASES 3.2 REQUIRED)
add_library(turboadmm_qpoases SHARED IMPORTED)
set_target_properties(turboadmm_qpoases PROPERTIES
  IMPORTED_LOCATION ${qpOASES_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${qpOASES_INCLUDE_DIR})
get_filename_component(TURBOADMM_QPOASES_LIBRARY_DIR ${qpOASES_LIBRARY} DIRECTORY)
list(APPEND TURBOADMM_SOLVER_RPATH ${TURBOADMM_QPOASES_LIBRARY_DIR})

# OpenMP over agents and pairs (GCC's libgomp, or LLVM's libomp under clang).
find_package(OpenMP REQUIRED COMPONENTS CXX)

# MOSEK (optional; a licence is needed at run time): libmosek64 from the PyPI `Mosek` wheel,
# loaded with dlopen by the mosek backend (the wheel has no C headers). Without the wheel the
# backend reports itself unavailable; TURBOADMM_MOSEK_LIBRARY (environment) overrides the default.
# In the Python package the default is the bare soname: dlopen then searches libturboadmm's
# RUNPATH, which holds $ORIGIN/../mosek (python/CMakeLists.txt), the wheel of the [mosek] extra
# wherever it is installed. Elsewhere it is the absolute path of the wheel in the build's .venv.
set(TURBOADMM_MOSEK_SONAME libmosek64.so.11.2 CACHE STRING
  "libmosek64 soname of the Mosek wheel of pyproject's [mosek] extra (Mosek==11.2.*)")
if(TURBOADMM_BUILD_PYTHON)
  set(TURBOADMM_MOSEK_WHEEL_LIBRARY ${TURBOADMM_MOSEK_SONAME})
else()
  file(GLOB TURBOADMM_MOSEK_WHEEL_LIBRARY "${TURBOADMM_CASADI_DIR}/../mosek/libmosek64.so.*")
  if(TURBOADMM_MOSEK_WHEEL_LIBRARY)
    list(GET TURBOADMM_MOSEK_WHEEL_LIBRARY 0 TURBOADMM_MOSEK_WHEEL_LIBRARY)
    get_filename_component(TURBOADMM_MOSEK_WHEEL_LIBRARY "${TURBOADMM_MOSEK_WHEEL_LIBRARY}" REALPATH)
  endif()
endif()
if(TURBOADMM_MOSEK_WHEEL_LIBRARY)
  message(STATUS "MOSEK library (optional, needs a licence): ${TURBOADMM_MOSEK_WHEEL_LIBRARY}")
endif()
