# host/task: the mission's state machine on scripted events and in closed
# loop with the kinematic simulation shared with tests/host/control.
if(TARGET khep::cmocka)
  khep_add_test(test_food SOURCES test_food.cpp LIBS khep::task khep::cmocka LABELS host)
  khep_add_test(test_mission SOURCES test_mission.cpp LIBS khep::task khep::cmocka LABELS host)
  target_include_directories(test_mission PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../control)
  target_include_directories(test_food PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../control)
endif()
