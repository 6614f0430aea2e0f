# tests/pil: processor in the loop (label pil): the S-loader and ROM word
# commands, the emulated CPU and kernel on hand-assembled images, and the
# real robot image against the simulated robot.
#
# Until tools/sim/CMakeLists.txt adds pil itself, khep::sim_pil is built
# from here.
if(NOT TARGET khep::sim_pil AND EXISTS ${PROJECT_SOURCE_DIR}/tools/sim/pil/CMakeLists.txt)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tools/sim/pil ${CMAKE_BINARY_DIR}/tools/sim/pil-from-tests)
endif()
if(NOT TARGET khep::sim_pil)
  khep_test_not_built("the pil tests (label pil)"
                      "khep::sim_pil needs Unicorn (Debian: libunicorn-dev), see tools/sim/pil")
  return()
endif()

khep_add_test(test_pil_sloader SOURCES test_pil_sloader.cpp
  LIBS khep::sim_pil khep::srec khep::cmocka LABELS pil)
khep_add_test(test_pil_cpu SOURCES test_pil_cpu.cpp
  LIBS khep::sim_pil khep::srec khep::cmocka LABELS pil)
# The ROM in front of the simulator's own stock-protocol emulator.
if(TARGET khep::sim_app)
  khep_add_test(test_pil_rom SOURCES test_pil_rom.cpp
    LIBS khep::sim_pil khep::sim_app khep::sim khep::srec khep::cmocka LABELS pil)
  set(KHEP_PIL_ROM_TEST test_pil_rom)
endif()
# A leak inside libunicorn itself (lsan.supp says which) under the sanitize preset.
set(KHEP_PIL_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
set_tests_properties(test_pil_sloader test_pil_cpu ${KHEP_PIL_ROM_TEST} PROPERTIES ENVIRONMENT "${KHEP_PIL_TEST_ENV}")

# The real robot image. The host build cannot compile it, so the m68k preset
# is configured once into ${CMAKE_BINARY_DIR}/m68k-image and rebuilt
# (incrementally) on every build of this tree; needs m68k-linux-gnu-gcc.
find_program(KHEP_M68K_GCC m68k-linux-gnu-gcc)
if(NOT KHEP_M68K_GCC)
  khep_test_not_built("test_pil_image, test_pil_sim_pty"
                      "m68k-linux-gnu-gcc not found (Debian: gcc-m68k-linux-gnu)")
  return()
endif()
set(KHEP_PIL_IMAGE_DIR ${CMAKE_BINARY_DIR}/m68k-image)
set(KHEP_PIL_IMAGE ${KHEP_PIL_IMAGE_DIR}/firmware/hal/khepera2/khep-firmware.s37)
add_custom_target(pil_m68k_image ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DBIN=${KHEP_PIL_IMAGE_DIR} -DWERROR=${KHEP_WERROR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_image.cmake
  BYPRODUCTS ${KHEP_PIL_IMAGE}
  COMMENT "pil: robot image (m68k preset in ${KHEP_PIL_IMAGE_DIR})"
  USES_TERMINAL
  VERBATIM)

khep_add_test(test_pil_image SOURCES test_pil_image.cpp
  LIBS khep::sim_pil khep::srec khep::sim khep::fw_core khep::hal_sim khep::proto khep::cmocka
  LABELS pil ARGS ${KHEP_PIL_IMAGE} TIMEOUT 300)
add_dependencies(test_pil_image pil_m68k_image)
set_tests_properties(test_pil_image PROPERTIES ENVIRONMENT "${KHEP_PIL_TEST_ENV}")

# The real programs over real pseudo-terminals: khep-flash into khep-sim's
# emulated ROM, khepd against the downloaded image, khep-sim --image.
if(TARGET khep-sim AND TARGET khep-flash)
  set(KHEP_PIL_KHEPD "")
  if(TARGET khepd)
    set(KHEP_PIL_KHEPD $<TARGET_FILE:khepd>)
  endif()
  khep_add_test(test_pil_sim_pty SOURCES test_pil_sim_pty.cpp
    LIBS khep::srec khep::proto khep::cmocka LABELS pil
    ARGS $<TARGET_FILE:khep-sim> $<TARGET_FILE:khep-flash> ${KHEP_PIL_IMAGE} ${KHEP_PIL_KHEPD}
    TIMEOUT 120)
  target_include_directories(test_pil_sim_pty PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
  add_dependencies(test_pil_sim_pty pil_m68k_image khep-sim khep-flash)
  if(TARGET khepd)
    add_dependencies(test_pil_sim_pty khepd)
  endif()
  # khep-sim children load libunicorn (its own leak, lsan.supp).
  set_tests_properties(test_pil_sim_pty PROPERTIES ENVIRONMENT "${KHEP_PIL_TEST_ENV}")
  khep_test_cost(HOST 12 SANITIZE 24 TESTS test_pil_sim_pty)
endif()
