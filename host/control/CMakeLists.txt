# khep::control: path follower, reactive IR avoidance, unstuck, routes in
# metres, frontier exploration, IR wall following and exploration for mapping (explorer). Depends on khep::planning (costmap, A*,
# smoothing) and, through it, khep::mapping and common/'s robot.h.
add_library(khep_control STATIC
  drive.cpp
  follower.cpp
  avoidance.cpp
  unstuck.cpp
  route.cpp
  frontier.cpp
  wall_follow.cpp
  wander.cpp
  explorer.cpp)
add_library(khep::control ALIAS khep_control)
target_include_directories(khep_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_control PUBLIC cxx_std_17)
target_link_libraries(khep_control
  PUBLIC khep::planning khep::pose khep::proto
  PRIVATE khep::warnings)
