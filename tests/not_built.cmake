# The test tests_not_built: fails listing the tests this build could not make
# (khep_test_not_built in tools/cmake/khep_add_test.cmake).
#   cmake -DLIST=<file, one "what: why" per line> -P not_built.cmake
file(STRINGS "${LIST}" lines)
list(LENGTH lines n)
foreach(l IN LISTS lines)
  message("not built: ${l}")
endforeach()
message(FATAL_ERROR "${n} group(s) of tests above were not built in this build folder; install "
                    "what they need (tools/setup.sh installs every Debian package khep uses) "
                    "and configure again")
