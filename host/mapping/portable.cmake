# khep::mapping_portable: the part of khep::mapping that is C++17 with no host
# library, so it builds for m68k-linux too: the IR response curve
# (ir_response.*), the integer map view (cell_map.hpp, header part), the
# occupancy grid and the IR inverse model (occupancy_grid.*,
# ir_inverse_model.*: integer in every update; doubles only to build the
# log-odds tables and convert map images). Included by this folder's
# CMakeLists.txt, and by the m68k-test builds of tests/host/localisation and
# tests/host/slam (where host/ is not configured) to link the localiser's and
# the SLAM's cores against the same code.
if(NOT TARGET khep_mapping_portable)
  add_library(khep_mapping_portable STATIC
    ${CMAKE_CURRENT_LIST_DIR}/ir_response.cpp
    ${CMAKE_CURRENT_LIST_DIR}/ir_inverse_model.cpp
    ${CMAKE_CURRENT_LIST_DIR}/occupancy_grid.cpp)
  add_library(khep::mapping_portable ALIAS khep_mapping_portable)
  target_include_directories(khep_mapping_portable PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
  target_compile_features(khep_mapping_portable PUBLIC cxx_std_17)
  target_link_libraries(khep_mapping_portable PUBLIC khep::fixed khep::pose PRIVATE khep::warnings)
endif()
