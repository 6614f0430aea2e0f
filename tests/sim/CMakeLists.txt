# tests/sim: khep-sim (label sim). The unit tests drive khep::sim directly;
# the session tests start the real khep-sim binary on a real pseudo-terminal
# and talk to it through termios, no mocks.
if(NOT TARGET khep::sim OR NOT TARGET khep::cmocka)
  return()
endif()

khep_add_test(test_sim_physics SOURCES test_sim_physics.cpp
  LIBS khep::sim khep::cmocka LABELS sim)
khep_test_cost(SANITIZE 25 TESTS test_sim_physics)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sim_ir.cpp)
  khep_add_test(test_sim_ir SOURCES test_sim_ir.cpp
    LIBS khep::sim khep::cmocka LABELS sim)
endif()

khep_add_test(test_sim_kidnap SOURCES test_sim_kidnap.cpp
  LIBS khep::sim khep::cmocka LABELS sim)

# The committed arenas and robot variants (tools/sim/worlds, tools/sim/robots)
# and the refused robot files in tests/sim/robots.
khep_add_test(test_sim_robots SOURCES test_sim_robots.cpp
  LIBS khep::sim khep::cmocka LABELS sim)

if(TARGET khep::sim_app)
  khep_add_test(test_sim_link_faults SOURCES test_sim_link_faults.cpp
    LIBS khep::sim_app khep::cmocka LABELS sim)
endif()

# Session tests: the real binary, passed as the first argument.
if(TARGET khep-sim)
  foreach(t test_sim_stock_pty test_sim_binary_pty test_sim_determinism test_sim_ir_table)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
      khep_add_test(${t} SOURCES ${t}.cpp
        LIBS khep::proto khep::cmocka LABELS sim
        ARGS $<TARGET_FILE:khep-sim> TIMEOUT 180)
    endif()
  endforeach()
endif()

# The arenas and robot files through the real khep-sim, khepd and khep-eval
# (tools/eval/khep-eval from the source tree, on these two programs).
if(TARGET khep-sim AND TARGET khepd)
  add_test(NAME sim_worlds_robots
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/worlds_robots.sh
                   $<TARGET_FILE:khepd> $<TARGET_FILE:khep-sim>
           WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}/tests")
  set_tests_properties(sim_worlds_robots PROPERTIES LABELS sim TIMEOUT 120)
  khep_slow_when_sanitized(sim_worlds_robots)  # 26 s there; the host preset runs it in CI
endif()
