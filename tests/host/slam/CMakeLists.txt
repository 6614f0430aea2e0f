# host/slam tests.
#
# Host build: CMocka unit tests against khep::slam, plus the portable
# bit-exactness program test_slam_hash (label host).
# m68k-test build (tests/CMakeLists.txt adds this folder; host/ is not
# configured there): the SLAM core and the localisation core it uses are
# compiled directly from their sources with m68k-linux-gnu-g++, against the
# portable part of mapping, and test_slam_hash runs under qemu-m68k (label
# m68k). Both compare the final hash with slam_expected_hash.txt, produced
# on x86-64.
if(TARGET khep::slam)
  set(khep_slam_lib khep::slam)
  set(khep_slam_label host)
else()
  include(${PROJECT_SOURCE_DIR}/host/slam/sources.cmake)
  include(${PROJECT_SOURCE_DIR}/host/localisation/sources.cmake)
  khep_add_localisation_core()
  add_library(khep_slam_core STATIC ${KHEP_SLAM_SOURCES})
  target_include_directories(khep_slam_core PUBLIC ${KHEP_SLAM_DIR}/include)
  target_compile_features(khep_slam_core PUBLIC cxx_std_17)
  target_link_libraries(khep_slam_core PUBLIC khep_localisation_core PRIVATE khep::warnings)
  set(khep_slam_lib khep_slam_core)
  set(khep_slam_label m68k)
endif()

khep_add_test(test_slam_hash SOURCES test_slam_hash.cpp
  LIBS ${khep_slam_lib} khep::check
  ARGS host/slam/slam_expected_hash.txt
  LABELS ${khep_slam_label} TIMEOUT 600)

if(TARGET khep::cmocka AND TARGET khep::slam)
  # 2 s on the host preset. Under sanitize the ten-seed loop case alone took
  # 30-48 s of CI, so there it is a test of its own, slow; the other cases
  # (one of them runs the loop twice, resampling included) stay in CI.
  if(KHEP_SANITIZE)
    khep_add_test(test_rbpf_slam SOURCES test_rbpf_slam.cpp LIBS khep::slam khep::cmocka
      LABELS host ARGS --skip "test_loop_*")
    add_test(NAME test_rbpf_slam_loop COMMAND test_rbpf_slam --only "test_loop_*")
    set_tests_properties(test_rbpf_slam_loop PROPERTIES LABELS host TIMEOUT 600)
    khep_slow_when_sanitized(test_rbpf_slam_loop)
  else()
    khep_add_test(test_rbpf_slam SOURCES test_rbpf_slam.cpp LIBS khep::slam khep::cmocka LABELS host)
  endif()
endif()
