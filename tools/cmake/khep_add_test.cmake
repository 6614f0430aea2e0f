# khep_add_test(NAME SOURCES src... [LIBS lib...] [LABELS label...] [ARGS arg...]
#               [WILL_FAIL] [TIMEOUT s])
#
# One executable per unit; the ctest name equals the executable name. Tests run from the
# source tree's tests/ folder so fixture paths are stable (tests/fixtures/...). On the
# m68k-test build CMAKE_CROSSCOMPILING_EMULATOR makes ctest run them under qemu-m68k.
function(khep_add_test name)
  cmake_parse_arguments(T "WILL_FAIL" "TIMEOUT" "SOURCES;LIBS;LABELS;ARGS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} khep::warnings)
  add_test(NAME ${name} COMMAND ${name} ${T_ARGS}
           WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}/tests")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
  if(T_WILL_FAIL)
    set_tests_properties(${name} PROPERTIES WILL_FAIL TRUE)
  endif()
endfunction()
