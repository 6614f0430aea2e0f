# libFuzzer targets for every reader of untrusted input (README.md here):
# the frame parser, the world file, the map files, the .klog, S-records and
# khepd's configuration. The host build uses gcc, so the targets are built
# by clang in a separate CMake build (clang/CMakeLists.txt, configured here
# as an ExternalProject); only in the plain host preset (the sanitize
# preset already runs everything under ASan/UBSan), and only when clang is
# installed.
#
# Each target has three tests: fuzz_<name>_regressions (label fuzz, host and
# sanitize presets, gcc) replays the saved regression inputs; fuzz_<name>
# (label fuzz) replays them under libFuzzer and then runs a fixed number of
# executions (CI); fuzz_<name>_long (labels fuzz, slow) fuzzes for
# KHEP_FUZZ_SECONDS (default 300). The seeds are made by the test fuzz_seeds.
if(NOT KHEP_TARGET STREQUAL "host")
  return()
endif()
set(khep_fuzzers parser world map klog srec config)

# fuzz_<name>_regressions: the same targets built by gcc with a plain main
# (replay_main.cpp) that replays the saved regression inputs, so the host
# and sanitize presets run every one of them without clang.
set(fuzz_libs_parser khep::proto)
set(fuzz_libs_world khep::world)
set(fuzz_libs_map khep::mapping)
set(fuzz_libs_klog khep::log)
set(fuzz_libs_srec khep::srec)
set(fuzz_libs_config khep::app)
set(fuzz_source_parser fuzz_parser.c)
foreach(f ${khep_fuzzers})
  if(NOT DEFINED fuzz_source_${f})
    set(fuzz_source_${f} fuzz_${f}.cpp)
  endif()
  if(BUILD_TESTING)
    khep_add_test(fuzz_${f}_regressions SOURCES ${fuzz_source_${f}} replay_main.cpp
      LIBS ${fuzz_libs_${f}} ARGS ${PROJECT_SOURCE_DIR}/tests/regression ${f} LABELS fuzz
      TIMEOUT 60)
  endif()
endforeach()
if(KHEP_SANITIZE)
  return()
endif()
find_program(KHEP_CLANG clang)
find_program(KHEP_CLANGXX clang++)
if(NOT KHEP_CLANG OR NOT KHEP_CLANGXX)
  foreach(f ${khep_fuzzers})
    khep_test_not_built(fuzz_${f}
      "clang not found (Debian: clang libclang-rt-14-dev libfuzzer-14-dev)")
  endforeach()
  return()
endif()

set(fuzz_build ${CMAKE_CURRENT_BINARY_DIR}/clang)
set(fuzz_bins "")
foreach(f ${khep_fuzzers})
  list(APPEND fuzz_bins ${fuzz_build}/fuzz_${f})
endforeach()
set(fuzz_launchers "")
foreach(lang C CXX)
  if(CMAKE_${lang}_COMPILER_LAUNCHER)
    list(APPEND fuzz_launchers -DCMAKE_${lang}_COMPILER_LAUNCHER=${CMAKE_${lang}_COMPILER_LAUNCHER})
  endif()
endforeach()
include(ExternalProject)
# BUILD_ALWAYS: the inner build tracks the sources itself; a build with
# nothing changed costs one ninja call.
ExternalProject_Add(khep_fuzzers
  SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/clang
  BINARY_DIR ${fuzz_build}
  CMAKE_ARGS -DCMAKE_C_COMPILER=${KHEP_CLANG} -DCMAKE_CXX_COMPILER=${KHEP_CLANGXX}
             -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKHEP_SOURCE_DIR=${PROJECT_SOURCE_DIR}
             ${fuzz_launchers}
  BUILD_ALWAYS ON
  INSTALL_COMMAND ""
  BUILD_BYPRODUCTS ${fuzz_bins}
  USES_TERMINAL_BUILD ON)

if(NOT BUILD_TESTING)
  return()
endif()

# The seeds: from the repository's fixtures, worlds and maps, and for the
# .klog from a log recorded by a short simulated run.
set(fuzz_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)
set(fuzz_run ${CMAKE_CURRENT_BINARY_DIR}/klog-run)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME fuzz_seeds
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py ${PROJECT_SOURCE_DIR}
    ${fuzz_seeds} $<TARGET_FILE:khepd> ${fuzz_run})
set_tests_properties(fuzz_seeds PROPERTIES LABELS fuzz TIMEOUT 120 FIXTURES_SETUP fuzz_seeds)

# Executions per target in CI, after the seed corpus's replay: a smoke run
# on every push (at four times these counts the six took 196 s beside the
# other tests of a clean-clone CI on two cores, a third of its test time);
# fuzz_<name>_long (label slow) searches for minutes.
set(fuzz_runs_parser 25000)
set(fuzz_runs_world 1000)
set(fuzz_runs_map 2000)
set(fuzz_runs_klog 2000)
set(fuzz_runs_srec 8000)
set(fuzz_runs_config 5000)
set(fuzz_dict_world ${CMAKE_CURRENT_SOURCE_DIR}/yaml.dict)
set(fuzz_dict_map ${CMAKE_CURRENT_SOURCE_DIR}/yaml.dict)
set(fuzz_dict_config ${CMAKE_CURRENT_SOURCE_DIR}/yaml.dict)
set(fuzz_dict_srec ${CMAKE_CURRENT_SOURCE_DIR}/srec.dict)
foreach(f ${khep_fuzzers})
  if(NOT DEFINED fuzz_dict_${f})
    set(fuzz_dict_${f} -)
  endif()
  set(args ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh fuzz_${f} ${fuzz_build}/fuzz_${f}
    ${fuzz_seeds}/${f} ${CMAKE_CURRENT_BINARY_DIR}/corpus/${f}
    ${PROJECT_SOURCE_DIR}/tests/regression ${fuzz_dict_${f}})
  add_test(NAME fuzz_${f} COMMAND ${args} runs ${fuzz_runs_${f}})
  set_tests_properties(fuzz_${f} PROPERTIES LABELS fuzz TIMEOUT 300
    FIXTURES_REQUIRED fuzz_seeds)
  # -max_total_time bounds the run; the timeout only catches a stuck fuzzer.
  add_test(NAME fuzz_${f}_long COMMAND ${args} seconds)
  set_tests_properties(fuzz_${f}_long PROPERTIES LABELS "fuzz;slow" TIMEOUT 7200
    FIXTURES_REQUIRED fuzz_seeds RUN_SERIAL TRUE)
endforeach()
# The seeds first, so that the longest smoke runs can start early.
khep_test_cost(HOST 100 TESTS fuzz_seeds)
khep_test_cost(HOST 30 TESTS fuzz_srec)
khep_test_cost(HOST 20 TESTS fuzz_klog)
khep_test_cost(HOST 17 TESTS fuzz_map)
