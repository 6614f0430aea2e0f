# khep::proto: the wire (message table, codecs, CRC, framing). Portable C99,
# built unchanged for the robot, for m68k-linux under qemu and for the PC.
add_library(khep_proto STATIC src/proto.c src/crc16.c src/frame.c)
add_library(khep::proto ALIAS khep_proto)
target_include_directories(khep_proto PUBLIC include)
target_compile_features(khep_proto PUBLIC c_std_99)
target_link_libraries(khep_proto PRIVATE khep::warnings)

# khep::fixed: Q formats, binary angles, table sin/cos, isqrt, atan2.
# KHEP_FIXED_NO64 selects the 32x32->32-only multiply path (bit-identical).
option(KHEP_FIXED_NO64 "khep::fixed without 64-bit multiplies" OFF)
add_library(khep_fixed STATIC src/fixed.c)
add_library(khep::fixed ALIAS khep_fixed)
target_include_directories(khep_fixed PUBLIC include)
target_compile_features(khep_fixed PUBLIC c_std_99)
target_link_libraries(khep_fixed PRIVATE khep::warnings)
if(KHEP_FIXED_NO64)
  target_compile_definitions(khep_fixed PRIVATE KHEP_FIXED_NO64)
endif()

# The other variant, for tests/common/fixed (both paths are always tested).
if(BUILD_TESTING AND NOT KHEP_TARGET STREQUAL "robot")
  add_library(khep_fixed_no64 STATIC src/fixed.c)
  add_library(khep::fixed_no64 ALIAS khep_fixed_no64)
  target_include_directories(khep_fixed_no64 PUBLIC include)
  target_compile_features(khep_fixed_no64 PUBLIC c_std_99)
  target_link_libraries(khep_fixed_no64 PRIVATE khep::warnings)
  target_compile_definitions(khep_fixed_no64 PRIVATE KHEP_FIXED_NO64)
endif()

# khep::odom: the shared differential-drive integrator (firmware, sim, host).
add_library(khep_odom STATIC src/odom.c)
add_library(khep::odom ALIAS khep_odom)
target_include_directories(khep_odom PUBLIC include)
target_compile_features(khep_odom PUBLIC c_std_99)
target_link_libraries(khep_odom PUBLIC khep::fixed khep::proto PRIVATE khep::warnings)

# khep::pose: the C++ pose and angle vocabulary (pose.hpp), header only, for
# the host modules, the simulator and the tools.
if(CMAKE_CXX_COMPILER_LOADED)
  add_library(khep_pose INTERFACE)
  add_library(khep::pose ALIAS khep_pose)
  target_include_directories(khep_pose INTERFACE include)
  target_compile_features(khep_pose INTERFACE cxx_std_17)
  target_link_libraries(khep_pose INTERFACE khep::fixed khep::proto)
endif()
