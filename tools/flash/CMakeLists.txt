# khep-flash: the S-record downloader (khepera2-hardware.md 8.2, 8.8).
#
#   khep::flash   the hand-shake over khep::io::SerialPort, the program
#                 output monitor (khep frames via khep::link)
#   khep-flash    main.cpp + console output, CLI11
#
# tools/CMakeLists.txt adds srec before flash; this fallback only matters
# if that order changes.
if(NOT TARGET khep::srec)
  add_subdirectory(../srec srec)
endif()
if(NOT TARGET khep::host_io OR NOT TARGET khep::link)
  message(STATUS "tools/flash: khep::host_io or khep::link missing, khep-flash not built")
  return()
endif()
find_package(CLI11 REQUIRED)

add_library(khep_flash STATIC
  src/loader.cpp
  src/monitor.cpp)
add_library(khep::flash ALIAS khep_flash)
target_include_directories(khep_flash PUBLIC include
  PRIVATE ${PROJECT_SOURCE_DIR}/firmware/hal/khepera2)  # kbios_codes.h: KTEST names
target_compile_features(khep_flash PUBLIC cxx_std_17)
target_link_libraries(khep_flash PUBLIC khep::host_io khep::link khep::srec
  PRIVATE khep::warnings)

add_executable(khep-flash main.cpp src/console.cpp)
target_include_directories(khep-flash PRIVATE src)
target_link_libraries(khep-flash PRIVATE khep::flash CLI11::CLI11 khep::warnings)
khep_cli11_sources(main.cpp)
