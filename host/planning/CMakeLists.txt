# khep::planning: costmap (inflation, wall cost, downsampling), A*, line-of-
# sight smoothing and the food-round visiting order. Depends on khep::mapping
# for MapImage only, and on common/'s robot.h for the body radius.
add_library(khep_planning STATIC
  costmap.cpp
  astar.cpp
  jump_search.cpp
  canonical_search.cpp
  canonical_moves.cpp
  coastal.cpp
  smooth.cpp
  tour.cpp)
add_library(khep::planning ALIAS khep_planning)
target_include_directories(khep_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_planning PUBLIC cxx_std_17)
target_link_libraries(khep_planning
  PUBLIC khep::mapping khep::proto
  PRIVATE khep::warnings)
