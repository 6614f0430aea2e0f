# The shared odometry against a double reference. Host: label common;
# m68k-test: label m68k (under qemu-m68k), with the same golden poses.
if(KHEP_TARGET STREQUAL "m68k-test")
  set(label m68k)
else()
  set(label common)
endif()
khep_add_test(test_odom SOURCES test_odom.c
  LIBS khep::odom khep::check m LABELS ${label})
