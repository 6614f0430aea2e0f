# host/localisation tests.
#
# Host build: CMocka unit tests against khep::localisation, plus the portable
# bit-exactness program test_amcl_hash (label host).
# m68k-test build (tests/CMakeLists.txt adds this folder; host/ is not
# configured there): the filter core is compiled directly from its sources
# (host/localisation/sources.cmake) with m68k-linux-gnu-g++, against the
# portable part of mapping (host/mapping/portable.cmake), and
# test_amcl_hash runs under qemu-m68k (label m68k). Both compare the final
# particle-set hash with amcl_expected_hash.txt, produced on x86-64.
if(TARGET khep::localisation)
  set(khep_loc_lib khep::localisation)
  set(khep_loc_label host)
else()
  include(${PROJECT_SOURCE_DIR}/host/localisation/sources.cmake)
  khep_add_localisation_core()
  set(khep_loc_lib khep_localisation_core)
  set(khep_loc_label m68k)
endif()

khep_add_test(test_amcl_hash SOURCES test_amcl_hash.cpp
  LIBS ${khep_loc_lib} khep::check
  ARGS host/localisation/amcl_expected_hash.txt
  LABELS ${khep_loc_label} TIMEOUT 600)

if(TARGET khep::cmocka AND TARGET khep::localisation)
  foreach(t test_fx_math test_motion_model test_ir_beam_model test_resampler test_scan_gate test_ir_floor
            test_odom_calibration test_localisability
            test_ir_calibration test_lost_stages test_hypotheses test_lamp_model)
    khep_add_test(${t} SOURCES ${t}.cpp LIBS khep::localisation khep::cmocka LABELS host)
  endforeach()
  khep_test_cost(SANITIZE 40 TESTS test_lost_stages)
  # In the simulator (khep::sim), through the trial harness of
  # tools/eval/loc; runs from tests/ like test_mission_sim.
  if(TARGET khep::loc_trial AND TARGET khep::sim_world)
    # Three seeds per case: about 20 s on the host preset, 3 minutes under
    # sanitize.
    khep_add_test(test_convergence SOURCES test_convergence.cpp
      LIBS khep::loc_trial khep::sim_world khep::cmocka LABELS host TIMEOUT 400)
    khep_slow_when_sanitized(test_convergence)
    khep_test_cost(HOST 60 TESTS test_convergence)
  endif()
endif()
