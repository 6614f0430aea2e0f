# Robot image checks (KHEP_TARGET=robot, label "image"): host-side python3
# over the products of firmware/hal/khepera2. Added by tests/CMakeLists.txt.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(img ${CMAKE_CURRENT_SOURCE_DIR})
set(k2 ${PROJECT_SOURCE_DIR}/firmware/hal/khepera2)

# The table is checked even while the image itself cannot link yet.
add_test(NAME image_codes
  COMMAND Python3::Interpreter ${img}/check_codes.py --codes ${k2}/kbios_codes.h
          --readme ${k2}/README.md)

find_program(KHEP_QEMU_M68K qemu-m68k)
if(NOT KHEP_QEMU_M68K)
  khep_test_not_built(image_libgcc "qemu-m68k not found (Debian: qemu-user)")
else()
  add_test(NAME image_libgcc
    COMMAND Python3::Interpreter ${img}/check_libgcc.py --cc ${CMAKE_C_COMPILER}
            --qemu ${KHEP_QEMU_M68K} --impl ${k2}/k2_libgcc.c
            --vectors ${img}/k2_libgcc_vectors.c)
endif()

set(image_tests image_codes)
if(KHEP_QEMU_M68K)
  list(APPEND image_tests image_libgcc)
endif()

if(TARGET khep_firmware)
  set(kteam_flag "")
  if(KHEP_KTEAM_LIB)
    set(kteam_flag --kteam-lib)
  endif()
  add_test(NAME image_srec
    COMMAND Python3::Interpreter ${img}/check_srec.py --s37 ${KHEP_K2_S37}
            --elf $<TARGET_FILE:khep_firmware> --codes ${k2}/kbios_codes.h)
  add_test(NAME image_srec_selftest
    COMMAND Python3::Interpreter ${img}/check_srec.py --selftest --s37 ${KHEP_K2_S37}
            --elf $<TARGET_FILE:khep_firmware> --codes ${k2}/kbios_codes.h)
  add_test(NAME image_elf
    COMMAND Python3::Interpreter ${img}/check_elf.py --elf $<TARGET_FILE:khep_firmware>
            --objdump ${CMAKE_OBJDUMP} --nm ${CMAKE_NM} --libgcc ${KHEP_K2_LIBGCC}
            --codes ${k2}/kbios_codes.h --ldscript ${k2}/khepera2.ld
            --map $<TARGET_FILE_DIR:khep_firmware>/khep_firmware.map
            --link-dir ${CMAKE_BINARY_DIR} ${kteam_flag})
  add_test(NAME image_size
    COMMAND ${CMAKE_COMMAND} -DSIZE=${CMAKE_SIZE} -DELF=$<TARGET_FILE:khep_firmware>
            -DTEXT_BUDGET=${KHEP_K2_TEXT_BUDGET} -DRAM_BUDGET=${KHEP_K2_RAM_BUDGET}
            -P ${k2}/size_report.cmake)
  list(APPEND image_tests image_srec image_srec_selftest image_elf image_size)
endif()
set_tests_properties(${image_tests} PROPERTIES LABELS image TIMEOUT 120)
