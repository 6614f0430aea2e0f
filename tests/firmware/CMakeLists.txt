# Firmware tests: the core on hal/fake. Host: one CMocka executable per unit
# (label firmware) and the portable conformance program. m68k-test: only the
# conformance program, under qemu-m68k (label m68k).
set(fw_harness ${CMAKE_CURRENT_SOURCE_DIR}/fw_harness.c)

if(TARGET khep::cmocka)
  foreach(t test_fw_watchdog test_fw_commands test_fw_odom test_fw_telemetry test_fw_ramp test_fw_sched)
    khep_add_test(${t} SOURCES ${t}.c ${fw_harness}
      LIBS khep::fw_core khep::hal_fake khep::cmocka LABELS firmware)
    target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  endforeach()
  target_link_libraries(test_fw_odom PRIVATE m)
  # White-box: calls fw_dispatch() with frames the parser would never pass.
  target_include_directories(test_fw_commands PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/../../firmware/core/src)
endif()
