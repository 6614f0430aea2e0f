# Firmware tests: the core on hal/fake. Host: one CMocka executable per unit
# (label firmware) and the portable conformance program. m68k-test: only the
# conformance program, under qemu-m68k (label m68k), against the same files.
set(fw_harness ${CMAKE_CURRENT_SOURCE_DIR}/fw_harness.c)

if(TARGET khep::cmocka)
  foreach(t test_fw_watchdog test_fw_commands test_fw_odom test_fw_telemetry
            test_fw_ramp test_fw_sched)
    khep_add_test(${t} SOURCES ${t}.c ${fw_harness}
      LIBS khep::fw_core khep::hal_fake khep::cmocka LABELS firmware)
    target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  endforeach()
  target_link_libraries(test_fw_odom PRIVATE m)
  # White-box: calls fw_dispatch() with frames the parser would never pass.
  target_include_directories(test_fw_commands PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/../../firmware/core/src)
endif()

# Conformance: TX bytes of scripted sessions == tests/fixtures/firmware/*.bin.
if(KHEP_TARGET STREQUAL "m68k-test")
  set(fw_conf_label m68k)
else()
  set(fw_conf_label firmware)
endif()
khep_add_test(test_fw_conformance SOURCES test_fw_conformance.c ${fw_harness}
  LIBS khep::fw_core khep::hal_fake khep::check LABELS ${fw_conf_label})
target_include_directories(test_fw_conformance PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Regenerating the fixtures reproduces the checked-in files.
add_test(NAME test_fw_conformance_regen
  COMMAND ${CMAKE_COMMAND} -DPROG=$<TARGET_FILE:test_fw_conformance>
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/fw_fixtures_regen
          -DREF=${CMAKE_CURRENT_SOURCE_DIR}/../fixtures/firmware
          "-DEMU=${CMAKE_CROSSCOMPILING_EMULATOR}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/regen_check.cmake)
set_tests_properties(test_fw_conformance_regen PROPERTIES LABELS ${fw_conf_label}
  TIMEOUT 120)
