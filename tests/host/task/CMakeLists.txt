# host/task: food sensing, the open round order against brute force, the
# mission's shared context and each of its state units driven alone on given
# inputs (mission_fixture.hpp: a walled box), and the whole state machine on
# scripted events and in closed loop with the kinematic simulation shared
# with tests/host/control; test_mission_sim runs it against khep::sim's
# physics and sensor models on the iar2016 world.
if(TARGET khep::cmocka)
  foreach(t test_food test_round_order test_mission_context test_estimate_trust
            test_explore_state test_homing_state test_pick_up_state test_go_to_food_state
            test_drop_off_state test_relocalise_state test_unstuck_state test_mission)
    khep_add_test(${t} SOURCES ${t}.cpp LIBS khep::task khep::cmocka LABELS host)
    target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../control)
  endforeach()
  khep_test_cost(SANITIZE 35 TESTS test_mission)
  if(TARGET khep::sim_world)
    khep_add_test(test_mission_sim SOURCES test_mission_sim.cpp
      LIBS khep::task khep::sim_world khep::cmocka LABELS host)
    khep_slow_when_sanitized(test_mission_sim)
    target_include_directories(test_mission_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../control)
  endif()
endif()
