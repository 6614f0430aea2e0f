# The localiser's sources, shared by host/localisation/CMakeLists.txt and by
# the m68k-test build of tests/host/localisation (which compiles the filter
# core directly for m68k-linux; host/ is not configured there). Integer-only
# C++17 with no host-only libraries: it needs common/'s khep::fixed and
# khep::pose and the
# portable part of host/mapping (khep::mapping_portable: cell_map.hpp, the IR
# response curve), which host/mapping/portable.cmake defines.
set(KHEP_LOCALISATION_DIR ${CMAKE_CURRENT_LIST_DIR})
set(KHEP_LOCALISATION_SOURCES
  ${KHEP_LOCALISATION_DIR}/beam_map.cpp
  ${KHEP_LOCALISATION_DIR}/fx_math.cpp
  ${KHEP_LOCALISATION_DIR}/hypotheses.cpp
  ${KHEP_LOCALISATION_DIR}/ir_calibration.cpp
  ${KHEP_LOCALISATION_DIR}/ir_beam_model.cpp
  ${KHEP_LOCALISATION_DIR}/kld.cpp
  ${KHEP_LOCALISATION_DIR}/lamp_model.cpp
  ${KHEP_LOCALISATION_DIR}/localisability.cpp
  ${KHEP_LOCALISATION_DIR}/localiser.cpp
  ${KHEP_LOCALISATION_DIR}/odom_calibration.cpp
  ${KHEP_LOCALISATION_DIR}/odom_motion_model.cpp
  ${KHEP_LOCALISATION_DIR}/particle_filter.cpp
  ${KHEP_LOCALISATION_DIR}/particles.cpp
  ${KHEP_LOCALISATION_DIR}/rng.cpp)

# khep_localisation_core: the localiser's core as a library of its own, built
# from the sources above against khep::mapping_portable, for the m68k-test
# builds of tests/host/localisation and tests/host/slam (once, whichever
# folder asks first).
function(khep_add_localisation_core)
  if(TARGET khep_localisation_core)
    return()
  endif()
  include(${KHEP_LOCALISATION_DIR}/../mapping/portable.cmake)
  add_library(khep_localisation_core STATIC ${KHEP_LOCALISATION_SOURCES})
  target_include_directories(khep_localisation_core PUBLIC ${KHEP_LOCALISATION_DIR}/include)
  target_compile_features(khep_localisation_core PUBLIC cxx_std_17)
  target_link_libraries(khep_localisation_core
    PUBLIC khep::mapping_portable khep::fixed khep::pose PRIVATE khep::warnings)
endfunction()
