# Tests, one executable per unit, selected by label:
#   ctest -L common|firmware|host|sim|integration|m68k|fuzz
# On the host build CMocka is required; the m68k-test build runs the portable
# programs (tests/support/khep_check.h) under qemu-m68k with label m68k.
if(KHEP_TARGET STREQUAL "host")
  find_library(CMOCKA_LIBRARY cmocka REQUIRED)
  find_path(CMOCKA_INCLUDE_DIR cmocka.h REQUIRED)
  add_library(khep_cmocka INTERFACE)
  add_library(khep::cmocka ALIAS khep_cmocka)
  target_link_libraries(khep_cmocka INTERFACE ${CMOCKA_LIBRARY})
  # cmocka_cpp.hpp (tests/support): CMocka from C++, for every C++ test.
  target_include_directories(khep_cmocka INTERFACE ${CMOCKA_INCLUDE_DIR}
                             ${CMAKE_CURRENT_SOURCE_DIR}/support)
endif()

add_library(khep_check INTERFACE)
add_library(khep::check ALIAS khep_check)
target_include_directories(khep_check INTERFACE support)

# The robot build runs only the image checks (host-side scripts over the .s37);
# the m68k-test build only the portable programs (CMocka is not built for
# m68k; their folders skip CMocka targets when khep::cmocka does not exist).
if(KHEP_TARGET STREQUAL "robot")
  set(khep_test_dirs image)
elseif(KHEP_TARGET STREQUAL "m68k-test")
  set(khep_test_dirs common firmware host/localisation host/slam)
else()
  set(khep_test_dirs common firmware host sim integration browser fuzz flash pil eval)
endif()
foreach(dir ${khep_test_dirs})
  add_subdirectory(${dir})
endforeach()

# A test that could not be built because a tool is missing fails here, with
# its reason, instead of passing by its absence.
get_property(khep_not_built GLOBAL PROPERTY KHEP_TESTS_NOT_BUILT)
if(khep_not_built)
  list(JOIN khep_not_built "\n" khep_not_built_text)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tests-not-built.txt "${khep_not_built_text}\n")
  add_test(NAME tests_not_built
    COMMAND ${CMAKE_COMMAND} -DLIST=${CMAKE_CURRENT_BINARY_DIR}/tests-not-built.txt
            -P ${CMAKE_CURRENT_SOURCE_DIR}/not_built.cmake)
  set_tests_properties(tests_not_built PROPERTIES LABELS "common;build")
else()
  file(REMOVE ${CMAKE_CURRENT_BINARY_DIR}/tests-not-built.txt)
endif()
