# khep-flash and khep::srec tests (label flash). Host build only (CMocka).
if(NOT TARGET khep::cmocka OR NOT TARGET khep::srec)
  return()
endif()

khep_add_test(test_srec SOURCES test_srec.cpp
  LIBS khep::srec khep::cmocka LABELS flash)
