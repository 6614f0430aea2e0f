# The SLAM core's sources, shared by host/slam/CMakeLists.txt and by the
# m68k-test build of tests/host/slam (host/ is not configured there). Integer
# C++17 in every update, no host-only library: it needs localisation's core
# (host/localisation/sources.cmake) and khep::mapping_portable.
set(KHEP_SLAM_DIR ${CMAKE_CURRENT_LIST_DIR})
set(KHEP_SLAM_SOURCES ${KHEP_SLAM_DIR}/rbpf_slam.cpp)
