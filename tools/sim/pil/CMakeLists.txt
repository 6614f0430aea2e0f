# khep::sim_pil: processor in the loop for khep-sim (issue 6). The robot
# image itself (khep-firmware.s37) on an emulated 68020-class CPU (Unicorn,
# Debian's libunicorn-dev), with the K-Team kernel emulated at its trap
# interface from the board's one function-code table
# (firmware/hal/khepera2/kbios_codes.h), plus the ROM's S-loader and word
# commands. No dependency on the rest of tools/sim: the runner glues it to
# SimRobot and the pseudo-terminal (pil_board.hpp shows the calls).
#
# Added by tools/sim/CMakeLists.txt (add_subdirectory(pil)) or, until then,
# by tests/pil/CMakeLists.txt.
if(TARGET khep::sim_pil)
  return()
endif()
if(NOT TARGET khep::srec)
  message(STATUS "tools/sim/pil: khep::srec not available, khep::sim_pil not built")
  return()
endif()
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(KHEP_UNICORN QUIET IMPORTED_TARGET GLOBAL unicorn)
endif()
if(NOT KHEP_UNICORN_FOUND)
  message(STATUS "tools/sim/pil: unicorn (libunicorn-dev) not found, khep::sim_pil not built")
  return()
endif()

add_library(khep_sim_pil STATIC
  src/sloader.cpp
  src/rom.cpp
  src/cpu.cpp
  src/bios.cpp
  src/pil_board.cpp)
add_library(khep::sim_pil ALIAS khep_sim_pil)
target_include_directories(khep_sim_pil
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR}/firmware/hal/khepera2)  # kbios_codes.h only
target_compile_features(khep_sim_pil PUBLIC cxx_std_17)
target_link_libraries(khep_sim_pil
  PUBLIC khep::srec
  PRIVATE PkgConfig::KHEP_UNICORN khep::warnings)
