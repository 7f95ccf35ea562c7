# Under pip install . (scikit-build-core) the solver wheels are those that the Python running
# the build imports: with build isolation, pip's temporary build environment (the wheels pinned
# in pyproject's build-system.requires); with --no-build-isolation (make python), the project's
# .venv. They are found through the import system, not sysconfig: an isolated build's wheels
# are not in the interpreter's own site-packages.
find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND ${Python_EXECUTABLE} -c [=[
import importlib.util, os, sys
print(importlib.util.find_spec("casadi").submodule_search_locations[0])
print(next(os.path.join(p, "cmeel.prefix") for p in sys.path if os.path.isdir(os.path.join(p, "cmeel.prefix"))))
]=]
  OUTPUT_VARIABLE turboadmm_wheel_dirs OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE turboadmm_wheel_result ERROR_VARIABLE turboadmm_wheel_error)
if(NOT turboadmm_wheel_result EQUAL 0)
  message(FATAL_ERROR "The solver wheels (casadi, cmeel-qpoases, libproxsuite) are not importable by "
    "${Python_EXECUTABLE}; they are build requirements (pyproject.toml):\n${turboadmm_wheel_error}")
endif()
string(REPLACE "\n" ";" turboadmm_wheel_dirs "${turboadmm_wheel_dirs}")
list(GET turboadmm_wheel_dirs 0 turboadmm_casadi_found)
list(GET turboadmm_wheel_dirs 1 turboadmm_cmeel_prefix)
# Always those of this Python: a cached path from another environment would be stale.
set(TURBOADMM_CASADI_DIR ${turboadmm_casadi_found} CACHE PATH "The casadi wheel's package folder" FORCE)
list(PREPEND CMAKE_PREFIX_PATH ${turboadmm_cmeel_prefix})

# The site-packages folders holding the wheels: installed libraries reach the solver libraries
# relative to them (python/CMakeLists.txt), since the wheels are siblings of turboadmm/ there.
get_filename_component(turboadmm_casadi_site ${TURBOADMM_CASADI_DIR} DIRECTORY)
get_filename_component(turboadmm_cmeel_site ${turboadmm_cmeel_prefix} DIRECTORY)
set(TURBOADMM_WHEEL_SITES ${turboadmm_casadi_site} ${turboadmm_cmeel_site})
list(REMOVE_DUPLICATES TURBOADMM_WHEEL_SITES)
