# The fuzz build: the readers under test and their libFuzzer targets,
# compiled by clang with -fsanitize=fuzzer,address,undefined. The host
# build uses gcc, which has no libFuzzer, so tests/fuzz/CMakeLists.txt
# configures this folder as a separate CMake build (an ExternalProject in
# build/host/tests/fuzz/clang) and its tests run the programs made here.
#
# The modules come in through their own CMakeLists.txt, so a source added
# to a reader is fuzzed with it. Every module links khep::warnings
# PRIVATE; here that target carries the instrumentation instead of the
# warning set, so exactly the modules' own code is instrumented (yaml-cpp,
# libpng and the C++ library are Debian's, uninstrumented).
cmake_minimum_required(VERSION 3.25)
project(khep_fuzz LANGUAGES C CXX)

set(KHEP_SOURCE_DIR "" CACHE PATH "The khep source tree")
if(NOT IS_DIRECTORY "${KHEP_SOURCE_DIR}/host")
  message(FATAL_ERROR "KHEP_SOURCE_DIR '${KHEP_SOURCE_DIR}' is not the khep source tree")
endif()
set(KHEP_TARGET host)
set(CMAKE_C_STANDARD 99)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

# One translation unit per module (a unity build): the instrumented compile
# of yaml-cpp's and the standard headers, once per file, was most of this
# build's time in CI (135 CPU s against 92 on this machine). A helper in an
# anonymous namespace must then be unique within its module, which this
# build checks.
set(CMAKE_UNITY_BUILD ON)

set(khep_fuzz_flags -g1 -O1 -fno-omit-frame-pointer -fno-sanitize-recover=all)
add_library(khep_warnings INTERFACE)
add_library(khep::warnings ALIAS khep_warnings)
target_compile_options(khep_warnings INTERFACE ${khep_fuzz_flags}
  -fsanitize=fuzzer-no-link,address,undefined)

foreach(dir common host/io host/link host/log host/mapping host/localisation host/world
    host/planning host/control tools/srec)
  add_subdirectory(${KHEP_SOURCE_DIR}/${dir} ${dir} EXCLUDE_FROM_ALL)
endforeach()

# khepd's configuration reader alone: khep::app would bring the whole
# pipeline with it.
find_package(yaml-cpp REQUIRED)
# Its ir_model and lamp_model sections and calibration files
# (ir_model_config.cpp, lamp_model_config.cpp) use the localiser's
# configuration structs, whose defaults (sensor poses, the lamp table) are
# khep::localisation's; its explore section (explore_config.cpp) holds the
# explorer's parameters, khep::control's.
add_library(khep_config STATIC ${KHEP_SOURCE_DIR}/host/app/khepd_config.cpp
                               ${KHEP_SOURCE_DIR}/host/app/ir_model_config.cpp
                               ${KHEP_SOURCE_DIR}/host/app/lamp_model_config.cpp
                               ${KHEP_SOURCE_DIR}/host/app/explore_config.cpp)
target_include_directories(khep_config PUBLIC ${KHEP_SOURCE_DIR}/host/app/include)
target_link_libraries(khep_config PUBLIC khep::link khep::host_io khep::mapping
                      khep::localisation khep::control yaml-cpp PRIVATE khep::warnings)

# khep_fuzzer(NAME SOURCE LIBS...): one libFuzzer program.
function(khep_fuzzer name source)
  add_executable(${name} ${KHEP_SOURCE_DIR}/tests/fuzz/${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_include_directories(${name} PRIVATE ${KHEP_SOURCE_DIR}/tests/fuzz)
  target_compile_options(${name} PRIVATE ${khep_fuzz_flags} -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

khep_fuzzer(fuzz_parser fuzz_parser.c khep::proto)
khep_fuzzer(fuzz_world fuzz_world.cpp khep::world)
khep_fuzzer(fuzz_map fuzz_map.cpp khep::mapping)
khep_fuzzer(fuzz_klog fuzz_klog.cpp khep::log)
khep_fuzzer(fuzz_srec fuzz_srec.cpp khep::srec)
khep_fuzzer(fuzz_config fuzz_config.cpp khep_config)
