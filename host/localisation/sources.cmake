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
