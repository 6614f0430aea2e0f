# mkfixture: writes tests/fixtures/packets (golden frames, their decoded .txt
# and MANIFEST.txt). The ctest regenerates them into the build tree and
# compares byte for byte with the checked-in files.
add_executable(mkfixture mkfixture.c)
target_link_libraries(mkfixture PRIVATE khep::proto khep::warnings)
if(BUILD_TESTING)
  add_test(NAME mkfixture_reproduces
    COMMAND ${CMAKE_COMMAND}
      -DMKFIXTURE=$<TARGET_FILE:mkfixture>
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/packets
      -DREF=${PROJECT_SOURCE_DIR}/tests/fixtures/packets
      -P ${CMAKE_CURRENT_SOURCE_DIR}/reproduce.cmake)
  set_tests_properties(mkfixture_reproduces PROPERTIES LABELS common)
endif()
