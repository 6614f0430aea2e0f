# khep::mapping_portable: the part of khep::mapping that is integer-only C++17
# with no host library, so it builds for m68k-linux too: the IR response
# curve (ir_response.*) and the integer map view (cell_map.hpp, header part).
# Included by this folder's CMakeLists.txt, and by the m68k-test build of
# tests/host/localisation (where host/ is not configured) to link the
# localiser's core against the same curve.
if(NOT TARGET khep_mapping_portable)
  add_library(khep_mapping_portable STATIC ${CMAKE_CURRENT_LIST_DIR}/ir_response.cpp)
  add_library(khep::mapping_portable ALIAS khep_mapping_portable)
  target_include_directories(khep_mapping_portable PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
  target_compile_features(khep_mapping_portable PUBLIC cxx_std_17)
  target_link_libraries(khep_mapping_portable PUBLIC khep::fixed PRIVATE khep::warnings)
endif()
