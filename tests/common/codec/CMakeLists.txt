# The C codec against tests/fixtures/packets. test_codec (CMocka) on the host;
# test_codec_portable (khep_check.h) on the host and under qemu-m68k.
add_library(khep_fixture_suite STATIC fixture_suite.c)
target_link_libraries(khep_fixture_suite PUBLIC khep::proto PRIVATE khep::warnings)
target_include_directories(khep_fixture_suite PUBLIC .)

if(KHEP_TARGET STREQUAL "m68k-test")
  set(label m68k)
else()
  set(label common)
endif()
khep_add_test(test_codec_portable SOURCES test_codec_portable.c
  LIBS khep_fixture_suite khep::check LABELS ${label})
if(TARGET khep::cmocka)
  khep_add_test(test_codec SOURCES test_codec.c
    LIBS khep_fixture_suite khep::cmocka LABELS common)
endif()
