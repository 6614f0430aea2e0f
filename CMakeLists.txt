# khep: firmware and host navigation stack for the K-Team Khepera II.
#
# One tree, four builds (see CMakePresets.json):
#   host       everything for this PC, with tests          KHEP_TARGET=host
#   sanitize   host build with ASan + UBSan                KHEP_TARGET=host
#   m68k       the robot image (freestanding CPU32)        KHEP_TARGET=robot
#   m68k-test  portable C built for m68k-linux, run by ctest under qemu-m68k
#                                                          KHEP_TARGET=m68k-test
cmake_minimum_required(VERSION 3.25)
project(khep VERSION 0.1.0 LANGUAGES C)

set(KHEP_TARGET "host" CACHE STRING "What to build: host, robot or m68k-test")
set_property(CACHE KHEP_TARGET PROPERTY STRINGS host robot m68k-test)
option(KHEP_WERROR "Treat warnings as errors (set in CI)" OFF)
option(KHEP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KHEP_ONLY_FAST_TESTS
       "Build only what the tests outside the label slow need (tools/test: sanitize, no --slow)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/tools/cmake")
include(warnings)
include(khep_add_test)
include(khep_pch)

if(KHEP_TARGET STREQUAL "host" OR KHEP_TARGET STREQUAL "m68k-test")
  enable_language(CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
endif()
include(CTest)
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

add_subdirectory(common)
add_subdirectory(firmware)
if(KHEP_TARGET STREQUAL "host")
  add_subdirectory(host)
  add_subdirectory(tools)
endif()
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
# Every C++ target above shares one precompiled header (host presets only).
khep_pch_reuse_all()
