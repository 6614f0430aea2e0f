# khep::world: the world file format (arena map, start, nest, food lamps and
# the simulated robot's parameters), its loader and checks, and the arena's
# walls as a grid. Linked by khep-sim and khepd alike.
find_package(yaml-cpp REQUIRED)

add_library(khep_world STATIC
  grid.cpp
  world.cpp
  world_io.cpp
  world_json.cpp)
add_library(khep::world ALIAS khep_world)
target_include_directories(khep_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_world PUBLIC cxx_std_17)
target_link_libraries(khep_world PUBLIC khep::mapping khep::pose PRIVATE yaml-cpp khep::warnings)
