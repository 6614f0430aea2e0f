# khep::mapping: occupancy grids (sparse tiled int16 log-odds), the IR inverse
# sensor model and response curve, ROS map_server map files, PNG rendering.
# Depends on common/'s fixed point only (plus yaml-cpp and libpng for files,
# and khep::host_io's atomic file writes).
find_package(yaml-cpp REQUIRED)
find_package(PNG REQUIRED)
include(${CMAKE_CURRENT_SOURCE_DIR}/portable.cmake)

add_library(khep_mapping STATIC
  cell_map.cpp
  map_io.cpp
  monotone_cubic.cpp
  mapper.cpp
  png_render.cpp)
add_library(khep::mapping ALIAS khep_mapping)
target_include_directories(khep_mapping PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_mapping PUBLIC cxx_std_17)
target_link_libraries(khep_mapping PUBLIC khep::mapping_portable khep::fixed khep::pose PRIVATE khep::warnings khep::host_io yaml-cpp PNG::PNG)
