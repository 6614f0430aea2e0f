# khep-flash and khep::srec tests (label flash). Host build only (CMocka).
if(NOT TARGET khep::cmocka OR NOT TARGET khep::srec)
  return()
endif()

khep_add_test(test_srec SOURCES test_srec.cpp
  LIBS khep::srec khep::cmocka LABELS flash)

# khep-flash itself over a pseudo-terminal against an in-test loader peer.
if(TARGET khep-flash AND TARGET khep::link)
  khep_add_test(test_flash_pty SOURCES test_flash_pty.cpp
    LIBS khep::srec khep::host_io khep::link khep::cmocka LABELS flash
    ARGS $<TARGET_FILE:khep-flash> TIMEOUT 300)
  add_dependencies(test_flash_pty khep-flash)
endif()
