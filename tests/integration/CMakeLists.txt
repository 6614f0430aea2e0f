# Integration: khepd and khep-sim as real processes over real pseudo-
# terminals, no mocks (label integration). Registered only when both
# programs are part of the build.
if(TARGET khepd AND TARGET khep-sim)
  foreach(t sim_binary sim_stock sim_fast_start restart watchdog log_cut klog_damage bad_input
          signals mission modes food_key ir_health disk_full resume link_faults link_flood
          mcap_export mission_picture localisability calibrate map_file explore slam slam_mission)
    add_test(NAME integration_${t}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh
                     $<TARGET_FILE:khepd> $<TARGET_FILE:khep-sim>
             WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}/tests")
    set_tests_properties(integration_${t} PROPERTIES LABELS integration TIMEOUT 180)
  endforeach()
  # log_cut runs two full sessions; under the sanitize preset it takes about
  # 120 s on 2 idle cores, and timed out at 180 s with another job running.
  set_tests_properties(integration_log_cut PROPERTIES TIMEOUT 360)
  khep_slow_when_sanitized(integration_log_cut integration_modes)
  # 55 to 100 s each under the sanitize preset (whole missions, replays and
  # exports of them, explorations); the host preset runs them in CI.
  khep_slow_when_sanitized(integration_resume integration_mission_picture integration_mcap_export
                           integration_klog_damage integration_signals integration_map_file
                           integration_explore)
  # Closed-loop slam runs (two of 3 min; one of 3 min, a replay and 5 s): 24 and
  # 17 s in the host preset on a quiet machine.
  khep_slow_when_sanitized(integration_slam integration_slam_mission)
  # AddressSanitizer keeps freed memory in quarantine (up to 256 MB), so an
  # RSS bound says nothing under the sanitize preset: the test then checks
  # every other bound and the host preset checks the RSS.
  if(KHEP_SANITIZE)
    set_property(TEST integration_link_flood APPEND PROPERTY ENVIRONMENT KHEP_SANITIZED=1)
  endif()
  # The longest first (khep_test_cost); the sanitize figures are for the
  # tests outside the label slow there.
  khep_test_cost(HOST 45 TESTS integration_log_cut)
  khep_test_cost(HOST 30 TESTS integration_mission_picture)
  khep_test_cost(HOST 25 TESTS integration_resume)
  khep_test_cost(HOST 24 TESTS integration_slam)
  khep_test_cost(HOST 20 TESTS integration_klog_damage integration_mcap_export)
  khep_test_cost(HOST 17 TESTS integration_slam_mission)
  khep_test_cost(HOST 16 TESTS integration_signals integration_modes)
  khep_test_cost(SANITIZE 40 TESTS integration_sim_binary)
  khep_test_cost(SANITIZE 35 TESTS integration_disk_full)
  khep_test_cost(SANITIZE 25 TESTS integration_localisability integration_mission
                 integration_ir_health)
  khep_test_cost(HOST 12 SANITIZE 22 TESTS integration_calibrate)
endif()
