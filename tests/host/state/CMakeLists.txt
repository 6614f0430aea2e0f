# host/state: the robot-state stage. test_sensor_health also checks the
# localiser's sensor mask on the iar2016 arena (its world file through
# khep::app's loader, three localisers side by side) after long stretches
# of robot time: under the sanitize preset it runs with --slow only (the
# host preset runs it in CI).
khep_add_test(test_sensor_health SOURCES test_sensor_health.cpp
  LIBS khep::state khep::localisation khep::app khep::cmocka LABELS host)
khep_slow_when_sanitized(test_sensor_health)
foreach(t test_pose_extrapolator test_robot_state test_dead_reckoning)
  khep_add_test(${t} SOURCES ${t}.cpp LIBS khep::state khep::cmocka LABELS host)
endforeach()
