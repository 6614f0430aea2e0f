# khep::state: the robot-state stage (mission time, dead reckoning, the pose
# now, IR sensor health, trusted and referred IR readings). Plain data in and
# out, robot time only. Uses control's IR lower envelope (IrBaseline) and
# common/'s odometry integrator.
add_library(khep_state STATIC
  dead_reckoning.cpp
  sensor_health.cpp
  pose_extrapolator.cpp
  robot_state.cpp)
add_library(khep::state ALIAS khep_state)
target_include_directories(khep_state PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_state PUBLIC cxx_std_17)
target_link_libraries(khep_state
  PUBLIC khep::control khep::odom khep::pose khep::proto
  PRIVATE khep::warnings)
