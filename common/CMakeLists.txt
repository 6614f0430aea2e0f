# khep::proto: the wire (message table, codecs, CRC, framing). Portable C99,
# built unchanged for the robot, for m68k-linux under qemu and for the PC.
add_library(khep_proto STATIC src/proto.c src/crc16.c src/frame.c)
add_library(khep::proto ALIAS khep_proto)
target_include_directories(khep_proto PUBLIC include)
target_compile_features(khep_proto PUBLIC c_std_99)
target_link_libraries(khep_proto PRIVATE khep::warnings)

# khep::fixed: Q formats, binary angles, table sin/cos, isqrt, atan2.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/fixed.c)
  add_library(khep_fixed STATIC src/fixed.c)
  add_library(khep::fixed ALIAS khep_fixed)
  target_include_directories(khep_fixed PUBLIC include)
  target_compile_features(khep_fixed PUBLIC c_std_99)
  target_link_libraries(khep_fixed PRIVATE khep::warnings)
endif()
