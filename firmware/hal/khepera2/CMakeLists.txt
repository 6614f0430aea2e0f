# The robot board (KHEP_TARGET=robot only): BIOS call stubs, hal.h on the
# K-Team BIOS, startup code, linker script and the S-record image.
#
#   khep::kbios_stubs   our trap stubs, one per KHEP_K2_BIOS_CALLS entry (weak)
#   khep::hal_khepera2  hal.h + k2_board.h on those stubs
#   khep_firmware       khep_firmware.elf -> khep-firmware.s37 + size report
#
# Options:
#   KHEP_KTEAM_LIB            path to K-Team's Khepera II library (.a); linked
#                             ahead of our weak stubs, so its functions win.
#                             UNTESTED here (the library is not public).
#   KHEP_K2_OBSERVED_HEADER   fill the image header with the values seen in
#                             public K-Team images instead of our own fields
#                             (crt0.S; meaning UNCERTAIN).
if(NOT KHEP_TARGET STREQUAL "robot")
  return()
endif()
enable_language(ASM)

set(KHEP_KTEAM_LIB "" CACHE FILEPATH "K-Team Khepera II library to link instead of our stubs (untested)")
option(KHEP_K2_OBSERVED_HEADER "Image header with the values seen in K-Team images" OFF)
set(KHEP_K2_TEXT_BUDGET 24576 CACHE STRING "Robot image budget: text + rodata bytes")
set(KHEP_K2_RAM_BUDGET 8192 CACHE STRING "Robot image budget: data + bss bytes")

add_library(khep_kbios_stubs STATIC kbios_stubs.S)
add_library(khep::kbios_stubs ALIAS khep_kbios_stubs)
target_include_directories(khep_kbios_stubs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_library(khep_hal_khepera2 STATIC hal_khepera2.c)
add_library(khep::hal_khepera2 ALIAS khep_hal_khepera2)
target_include_directories(khep_hal_khepera2
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_features(khep_hal_khepera2 PUBLIC c_std_99)
target_link_libraries(khep_hal_khepera2 PUBLIC khep::proto PRIVATE khep::warnings)
if(KHEP_KTEAM_LIB)
  target_link_libraries(khep_hal_khepera2 PUBLIC ${KHEP_KTEAM_LIB})
endif()
target_link_libraries(khep_hal_khepera2 PUBLIC khep::kbios_stubs)

# libgcc (integer helpers) is appended to every link by the toolchain file
# (tools/cmake/m68k-elf.cmake, KHEP_K2_LIBGCC); its 64-bit divide and
# bit-count members use bfffo, so k2_libgcc.c replaces them.
set(KHEP_K2_LIBGCC "${KHEP_K2_LIBGCC}" CACHE FILEPATH "libgcc.a of the robot compiler" FORCE)

# The image's firmware core: absent only while firmware/core is being written.
if(NOT TARGET khep::fw_core)
  message(STATUS "khep_firmware: firmware/core not present yet, image not built")
  return()
endif()

set(KHEP_K2_LDSCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/khepera2.ld)
add_executable(khep_firmware crt0.S main.c k2_libc.c k2_libgcc.c)
set_target_properties(khep_firmware PROPERTIES
  OUTPUT_NAME khep_firmware SUFFIX ".elf"
  LINK_DEPENDS ${KHEP_K2_LDSCRIPT})
target_link_libraries(khep_firmware PRIVATE
  khep::fw_core khep::hal_khepera2 khep::warnings)
set_source_files_properties(k2_libc.c PROPERTIES
  COMPILE_OPTIONS -fno-tree-loop-distribute-patterns)
if(KHEP_K2_OBSERVED_HEADER)
  set_source_files_properties(crt0.S PROPERTIES COMPILE_DEFINITIONS KHEP_K2_OBSERVED_HEADER)
endif()
target_link_options(khep_firmware PRIVATE
  -T ${KHEP_K2_LDSCRIPT} -Wl,--gc-sections -Wl,-Map=$<TARGET_FILE_DIR:khep_firmware>/khep_firmware.map
  -Wl,--no-undefined -Wl,--build-id=none)

set(KHEP_K2_S37 ${CMAKE_CURRENT_BINARY_DIR}/khep-firmware.s37)
# Relative names: objcopy writes the output's name into the S0 record, and
# the image must not depend on the build directory.
add_custom_command(TARGET khep_firmware POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O srec --srec-forceS3 $<TARGET_FILE_NAME:khep_firmware> khep-firmware.s37
  COMMAND ${CMAKE_COMMAND} -DSIZE=${CMAKE_SIZE} -DELF=$<TARGET_FILE:khep_firmware>
          -DS37=${KHEP_K2_S37} -DTEXT_BUDGET=${KHEP_K2_TEXT_BUDGET} -DRAM_BUDGET=${KHEP_K2_RAM_BUDGET}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/size_report.cmake
  BYPRODUCTS ${KHEP_K2_S37}
  WORKING_DIRECTORY $<TARGET_FILE_DIR:khep_firmware>
  COMMENT "khep-firmware.s37 and size report"
  VERBATIM)

# For tests/image.
set(KHEP_K2_S37 ${KHEP_K2_S37} CACHE INTERNAL "")
set(KHEP_K2_CODES_H ${CMAKE_CURRENT_SOURCE_DIR}/kbios_codes.h CACHE INTERNAL "")
