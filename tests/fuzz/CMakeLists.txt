# libFuzzer target for the frame parser. The host build uses gcc, so the
# target is compiled by invoking clang directly (-fsanitize=fuzzer,address,
# undefined); only in the plain host preset (the sanitize preset already
# runs everything under ASan/UBSan), and only when clang is installed.
# Run longer: KHEP_FUZZ_SECONDS=600 ctest --test-dir build/host -L fuzz -V
if(NOT KHEP_TARGET STREQUAL "host" OR KHEP_SANITIZE)
  return()
endif()
find_program(KHEP_CLANG clang)
if(NOT KHEP_CLANG)
  khep_test_not_built(fuzz_parser "clang not found (Debian: clang libclang-rt-14-dev libfuzzer-14-dev)")
  return()
endif()

set(fuzz_sources
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_parser.c
  ${PROJECT_SOURCE_DIR}/common/src/frame.c
  ${PROJECT_SOURCE_DIR}/common/src/proto.c
  ${PROJECT_SOURCE_DIR}/common/src/crc16.c)
set(fuzz_bin ${CMAKE_CURRENT_BINARY_DIR}/fuzz_parser)
add_custom_command(OUTPUT ${fuzz_bin}
  COMMAND ${KHEP_CLANG} -std=c99 -g -O1 -Wall -Wextra
    -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
    -I${PROJECT_SOURCE_DIR}/common/include ${fuzz_sources} -o ${fuzz_bin}
  DEPENDS ${fuzz_sources} ${PROJECT_SOURCE_DIR}/common/include/khep/proto.h
  COMMENT "Building the libFuzzer target fuzz_parser with clang"
  VERBATIM)
add_custom_target(fuzz_parser_clang ALL DEPENDS ${fuzz_bin})

if(BUILD_TESTING)
  add_test(NAME fuzz_parser
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${fuzz_bin}
      ${PROJECT_SOURCE_DIR}/tests/fixtures/packets
      ${CMAKE_CURRENT_BINARY_DIR}/corpus
      ${PROJECT_SOURCE_DIR}/tests/regression)
  # -max_total_time bounds the run; the timeout only catches a stuck fuzzer.
  set_tests_properties(fuzz_parser PROPERTIES LABELS fuzz TIMEOUT 7200)
endif()
