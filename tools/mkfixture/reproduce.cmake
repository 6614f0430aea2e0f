# ctest mkfixture_reproduces: regenerate the fixtures into OUT and require
# that OUT and REF hold the same files with the same bytes (diff -r also
# reports files present on one side only).
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
execute_process(COMMAND "${MKFIXTURE}" "${OUT}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mkfixture failed (${rc})")
endif()
execute_process(COMMAND diff -r "${OUT}" "${REF}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "tests/fixtures/packets differs from a regeneration; "
    "run: mkfixture tests/fixtures/packets (after a wire change) and review")
endif()
message(STATUS "fixtures reproduced byte for byte")
