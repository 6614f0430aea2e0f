# khep-eval: seeded mission trials (Python 3, Debian's python3-matplotlib and
# python3-yaml). The build writes <build>/tools/eval/khep-eval, a launcher
# that runs the code in this folder against the build's khepd and khep-sim;
# `cmake --build B --target khep-eval` builds those two programs.
# The localiser's own trials (khep-loc-eval, the trial harness of
# test_convergence): C++ on khep::sim, no Python.
add_subdirectory(loc)

if(NOT TARGET khepd OR NOT TARGET khep-sim)
  message(STATUS "tools/eval: khepd or khep-sim not built, khep-eval not set up")
  return()
endif()

# Debian's interpreter first: a python3 earlier on PATH (pyenv, venv) often
# lacks the Debian matplotlib and yaml modules.
find_program(KHEP_EVAL_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(KHEP_EVAL_PYTHON NAMES python3)
if(NOT KHEP_EVAL_PYTHON)
  message(STATUS "tools/eval: no python3, khep-eval not set up")
  return()
endif()

set(KHEP_EVAL_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
configure_file(khep-eval.in ${CMAKE_CURRENT_BINARY_DIR}/khep-eval.gen @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/khep-eval
     INPUT ${CMAKE_CURRENT_BINARY_DIR}/khep-eval.gen
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                      WORLD_READ WORLD_EXECUTE)
add_custom_target(khep-eval)
add_dependencies(khep-eval khepd khep-sim)
