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

# khep_test_not_built(WHAT WHY): a test this build cannot make because a tool
# or library it needs is missing. Never a silent pass: configuring warns, and
# the test tests_not_built (added by tests/CMakeLists.txt) fails naming each
# one, so tools/test and CI fail until the tool is installed (tools/setup.sh
# lists the Debian packages).
function(khep_test_not_built what why)
  set_property(GLOBAL APPEND PROPERTY KHEP_TESTS_NOT_BUILT "${what}: ${why}")
  message(WARNING "not built: ${what}: ${why}")
endfunction()

# khep_slow_when_sanitized(TEST...): label these tests slow in the sanitize
# preset. For closed-loop trials (whole simulated missions, minutes of robot
# time) and property tests over thousands of random cases, which take one to
# three minutes each under ASan + UBSan beside the others: tools/test
# runs them there only with --slow, while the host preset runs every one of
# them in CI, so each behaviour keeps a test that CI runs. They also run one
# at a time with nothing beside them (RUN_SERIAL): five of them at once kept
# both cores busy for minutes, and the real-time pty tests beside them then
# saw their peers late (integration_restart, integration_food_key failed so).
#
# With KHEP_ONLY_FAST_TESTS their programs are not built and the tests are
# disabled (ctest lists them as "Not Run (Disabled)"), since tools/test would
# not run them: 40 s of compiler time in the sanitize preset.
function(khep_slow_when_sanitized)
  if(KHEP_SANITIZE)
    set_property(TEST ${ARGN} APPEND PROPERTY LABELS slow)
    set_property(TEST ${ARGN} PROPERTY RUN_SERIAL TRUE)
    if(KHEP_ONLY_FAST_TESTS)
      set_property(TEST ${ARGN} PROPERTY DISABLED TRUE)
      foreach(t ${ARGN})
        if(TARGET ${t})
          khep_not_for_fast_tests(${t})
        endif()
      endforeach()
    endif()
  endif()
endfunction()

# khep_not_for_fast_tests(TARGET...): programs and libraries that no test
# outside the label slow runs (benchmarks, trial harnesses). With
# KHEP_ONLY_FAST_TESTS (tools/test sets it in the sanitize preset unless
# --slow; default OFF, so a plain build makes everything) they are left out of
# the default build; `cmake --build DIR --target T` still makes one.
function(khep_not_for_fast_tests)
  if(KHEP_ONLY_FAST_TESTS)
    set_property(TARGET ${ARGN} PROPERTY EXCLUDE_FROM_ALL TRUE)
  endif()
endfunction()

# khep_test_cost(HOST s SANITIZE s TESTS test...): about how many seconds
# these tests take on two cores in the host and the sanitize preset (0: not
# given). ctest starts the costliest first, so that on a clean clone (CI) a
# long test does not start late and then run alone at the end; after a run
# ctest keeps the measured times (Testing/Temporary/CTestCostData.txt) and
# uses those instead.
function(khep_test_cost)
  cmake_parse_arguments(C "" "HOST;SANITIZE" "TESTS" ${ARGN})
  if(KHEP_SANITIZE)
    set(cost ${C_SANITIZE})
  else()
    set(cost ${C_HOST})
  endif()
  if(cost)
    set_tests_properties(${C_TESTS} PROPERTIES COST ${cost})
  endif()
endfunction()
