# host/log: .klog format, torn tails, replay, info and export.
khep_add_test(test_klog SOURCES test_klog.cpp
  LIBS khep::log khep::cmocka LABELS host)
khep_add_test(test_klog_full SOURCES test_klog_full.cpp
  LIBS khep::log khep::cmocka LABELS host)
khep_add_test(test_mcap_writer SOURCES test_mcap_writer.cpp
  LIBS khep::log khep::cmocka LABELS host)
# The writer's fixture read by the MCAP checker written apart from it.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME mcap_check_fixture
           COMMAND ${Python3_EXECUTABLE} integration/mcap_check.py fixtures/mcap/two_messages.mcap
                   --topic /estimate --topic /events
           WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}/tests")
  set_tests_properties(mcap_check_fixture PROPERTIES LABELS host TIMEOUT 60)
else()
  khep_test_not_built(mcap_check_fixture "python3 not found (Debian: python3)")
endif()
