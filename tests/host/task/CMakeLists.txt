# host/task: food sensing, the open round order against brute force, and the
# mission's state machine on scripted events and in closed loop with the
# kinematic simulation shared with tests/host/control.
if(TARGET khep::cmocka)
  foreach(t test_food test_round_order test_mission)
    khep_add_test(${t} SOURCES ${t}.cpp LIBS khep::task khep::cmocka LABELS host)
    target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../control)
  endforeach()
endif()
