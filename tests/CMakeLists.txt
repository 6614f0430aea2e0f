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
  target_include_directories(khep_cmocka INTERFACE ${CMOCKA_INCLUDE_DIR})
endif()

add_library(khep_check INTERFACE)
add_library(khep::check ALIAS khep_check)
target_include_directories(khep_check INTERFACE support)

# The robot build runs only the image checks (host-side scripts over the .s37).
if(KHEP_TARGET STREQUAL "robot")
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/image/CMakeLists.txt)
    add_subdirectory(image)
  endif()
  return()
endif()

# The m68k-test build runs only the portable programs (CMocka is not built for
# m68k); their folders skip CMocka targets when khep::cmocka does not exist.
if(KHEP_TARGET STREQUAL "m68k-test")
  set(khep_test_dirs common firmware host/localisation)
else()
  set(khep_test_dirs common firmware host sim integration fuzz flash pil eval)
endif()
foreach(dir ${khep_test_dirs})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
