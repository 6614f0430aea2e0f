# Build the robot image for the pil tests: configure the m68k preset into
# BIN once (cmake -S SRC -B BIN --preset m68k), with the outer build's
# KHEP_WERROR, then build khep_firmware (incremental, so a no-op when the
# firmware did not change).
#   cmake -DSRC=<repo> -DBIN=<dir> -DWERROR=ON|OFF -P build_image.cmake
set(configured "")
if(EXISTS "${BIN}/CMakeCache.txt")
  file(STRINGS "${BIN}/CMakeCache.txt" configured REGEX "^KHEP_WERROR:BOOL=")
endif()
if(NOT configured STREQUAL "KHEP_WERROR:BOOL=${WERROR}")
  execute_process(
    COMMAND ${CMAKE_COMMAND} -S "${SRC}" -B "${BIN}" --preset m68k "-DKHEP_WERROR=${WERROR}"
    WORKING_DIRECTORY "${SRC}"
    RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    file(REMOVE "${BIN}/CMakeCache.txt")
    message(FATAL_ERROR "pil: configuring the m68k image build in ${BIN} failed")
  endif()
endif()
execute_process(
  COMMAND ${CMAKE_COMMAND} --build "${BIN}" --target khep_firmware
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pil: building the m68k image in ${BIN} failed")
endif()
