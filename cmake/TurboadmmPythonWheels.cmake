# Under pip install . (scikit-build-core) the solver wheels are those of the Python running
# the build (the project's .venv with --no-build-isolation): the same paths that
# scripts/deps-prefix.sh gives the normal build.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_paths()['purelib'])"
  OUTPUT_VARIABLE TURBOADMM_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
if(NOT TURBOADMM_CASADI_DIR)
  set(TURBOADMM_CASADI_DIR ${TURBOADMM_PYTHON_SITE}/casadi CACHE PATH "The casadi wheel's package folder" FORCE)
endif()
list(APPEND CMAKE_PREFIX_PATH ${TURBOADMM_PYTHON_SITE}/cmeel.prefix)
