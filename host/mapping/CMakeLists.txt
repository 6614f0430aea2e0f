# khep::mapping: occupancy grids (sparse tiled int16 log-odds), the IR inverse
# sensor model, ROS map_server map files and PNG rendering. Depends on
# common/'s fixed.h only (plus yaml-cpp and libpng for the file formats).
find_package(yaml-cpp REQUIRED)
find_package(PNG REQUIRED)

add_library(khep_mapping STATIC
  map_io.cpp)
add_library(khep::mapping ALIAS khep_mapping)
target_include_directories(khep_mapping PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(khep_mapping PUBLIC cxx_std_17)
target_link_libraries(khep_mapping PRIVATE khep::warnings yaml-cpp PNG::PNG)
