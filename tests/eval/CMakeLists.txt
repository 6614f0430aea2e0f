# khep-eval (tools/eval), label eval: the metrics against hand-made
# trajectories, maps and run folders (Python unittest), and a 2-seed box run
# of the real khepd + khep-sim through the built launcher; the soak
# (khep-eval --soak) and the fault table (tools/eval/fault-table): their
# verdicts on hand-made samples, a 90 s soak and three quick faults in CI,
# a 20 min soak and the whole table under the label slow.
if(NOT KHEP_EVAL_PYTHON)
  khep_test_not_built("eval_metrics, eval_plots, eval_box_2seeds, eval_soak_*, eval_fault_table*"
                      "python3 not found (Debian: python3)")
  return()
endif()
execute_process(COMMAND ${KHEP_EVAL_PYTHON} -c "import yaml, matplotlib"
                RESULT_VARIABLE khep_eval_modules OUTPUT_QUIET ERROR_QUIET)
if(NOT khep_eval_modules EQUAL 0)
  khep_test_not_built("eval_metrics, eval_plots, eval_box_2seeds, eval_soak_*, eval_fault_table*"
    "${KHEP_EVAL_PYTHON} cannot import yaml and matplotlib (Debian: python3-yaml python3-matplotlib)")
  return()
endif()

add_test(NAME eval_metrics
         COMMAND ${KHEP_EVAL_PYTHON} -m unittest -v test_metrics
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
# mapio reads worlds and maps through khep-sim (--print-world, --print-map).
set_tests_properties(eval_metrics PROPERTIES LABELS eval TIMEOUT 120
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;KHEP_SIM=$<TARGET_FILE:khep-sim>")

add_test(NAME eval_plots
         COMMAND ${KHEP_EVAL_PYTHON} -m unittest -v test_plots
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(eval_plots PROPERTIES LABELS eval TIMEOUT 60
                     ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

add_test(NAME eval_box_2seeds
         COMMAND ${KHEP_EVAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_e2e.py
                 ${CMAKE_BINARY_DIR}/tools/eval/khep-eval ${CMAKE_CURRENT_BINARY_DIR}/e2e)
set_tests_properties(eval_box_2seeds PROPERTIES LABELS eval TIMEOUT 300
                     ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
khep_test_cost(HOST 15 SANITIZE 12 TESTS eval_box_2seeds)

add_test(NAME eval_soak_units
         COMMAND ${KHEP_EVAL_PYTHON} -m unittest -v test_soak
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(eval_soak_units PROPERTIES LABELS eval TIMEOUT 60
                     ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# khep-eval --soak ROBOT_TIME SAMPLE_EVERY WARMUP: 90 s of robot time takes
# about 8 s here; 20 min about a minute on an idle machine.
add_test(NAME eval_soak_short
         COMMAND ${KHEP_EVAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_soak_run.py
                 ${CMAKE_BINARY_DIR}/tools/eval/khep-eval ${CMAKE_CURRENT_BINARY_DIR}/soak-short
                 90s 5s 30s)
set_tests_properties(eval_soak_short PROPERTIES LABELS eval TIMEOUT 180
                     ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
add_test(NAME eval_soak_20min
         COMMAND ${KHEP_EVAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_soak_run.py
                 ${CMAKE_BINARY_DIR}/tools/eval/khep-eval ${CMAKE_CURRENT_BINARY_DIR}/soak-20min
                 20m 60s 10m)
set_tests_properties(eval_soak_20min PROPERTIES LABELS "eval;slow" TIMEOUT 1200 RUN_SERIAL TRUE
                     ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
# AddressSanitizer's quarantine holds freed memory (up to 256 MB): under the
# sanitize preset the soaks check all but RSS; the host preset checks RSS.
if(KHEP_SANITIZE)
  set_property(TEST eval_soak_short eval_soak_20min APPEND PROPERTY ENVIRONMENT KHEP_SANITIZED=1)
endif()

# The fault table: real ptys, real processes killed, real file-size limits.
# The whole table runs real-time missions, so nothing runs beside it.
set(khep_fault_env PYTHONDONTWRITEBYTECODE=1 KHEPD=$<TARGET_FILE:khepd>
                   KHEP_SIM=$<TARGET_FILE:khep-sim>)
add_test(NAME eval_fault_table_quick
         COMMAND ${KHEP_EVAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_fault_table.py
                 ${PROJECT_SOURCE_DIR}/tools/eval/fault-table
                 ${CMAKE_CURRENT_BINARY_DIR}/fault-table-quick)
set_tests_properties(eval_fault_table_quick PROPERTIES LABELS eval TIMEOUT 180
                     ENVIRONMENT "${khep_fault_env}")
# Whole runs of khepd and khep-sim, 20 to 30 s each under the sanitize
# preset; the host preset runs them in CI.
khep_slow_when_sanitized(eval_box_2seeds eval_soak_short eval_fault_table_quick)
add_test(NAME eval_fault_table
         COMMAND ${KHEP_EVAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_fault_table.py
                 ${PROJECT_SOURCE_DIR}/tools/eval/fault-table
                 ${CMAKE_CURRENT_BINARY_DIR}/fault-table --all)
set_tests_properties(eval_fault_table PROPERTIES LABELS "eval;slow" TIMEOUT 900 RUN_SERIAL TRUE
                     ENVIRONMENT "${khep_fault_env}")
