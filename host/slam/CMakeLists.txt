# khep::slam: a fixed-point Rao-Blackwellised particle filter whose particles
# each carry an occupancy grid (copy-on-write tiles), on localisation's
# motion and IR beam models. Integer-only in every update.
include(${CMAKE_CURRENT_SOURCE_DIR}/sources.cmake)
add_library(khep_slam STATIC ${KHEP_SLAM_SOURCES})
add_library(khep::slam ALIAS khep_slam)
target_include_directories(khep_slam PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_slam PUBLIC cxx_std_17)
target_link_libraries(khep_slam PUBLIC khep::localisation khep::mapping khep::fixed khep::pose PRIVATE khep::warnings)
