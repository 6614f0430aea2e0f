# host/control: limiter, follower (closed loop in a kinematic simulation),
# avoidance, stall + unstuck, frontiers + routes, the wander, exploration for mapping. unicycle_sim.hpp
# is shared with tests/host/task.
if(TARGET khep::cmocka)
  foreach(t test_drive test_follower test_avoidance test_unstuck test_frontier test_wall_follow
      test_wander test_explorer)
    khep_add_test(${t} SOURCES ${t}.cpp LIBS khep::control khep::cmocka LABELS host)
  endforeach()
endif()
