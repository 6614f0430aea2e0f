# Fixed point against a double reference, with and without the 64-bit
# multiply path. Host: label common; m68k-test: label m68k (under qemu-m68k).
if(KHEP_TARGET STREQUAL "m68k-test")
  set(label m68k)
else()
  set(label common)
endif()
khep_add_test(test_fixed SOURCES test_fixed.c
  LIBS khep::fixed khep::check m LABELS ${label} ARGS test_fixed)
khep_add_test(test_fixed_no64 SOURCES test_fixed.c
  LIBS khep::fixed_no64 khep::check m LABELS ${label} ARGS test_fixed_no64)
