# khep-eval (tools/eval), label eval: the metrics against hand-made
# trajectories, maps and run folders (Python unittest), and a 2-seed box run
# of the real khepd + khep-sim through the built launcher.
if(NOT KHEP_EVAL_PYTHON)
  khep_test_not_built("eval_metrics, eval_box_2seeds" "python3 not found (Debian: python3)")
  return()
endif()
execute_process(COMMAND ${KHEP_EVAL_PYTHON} -c "import yaml, matplotlib"
                RESULT_VARIABLE khep_eval_modules OUTPUT_QUIET ERROR_QUIET)
if(NOT khep_eval_modules EQUAL 0)
  khep_test_not_built("eval_metrics, eval_box_2seeds"
    "${KHEP_EVAL_PYTHON} cannot import yaml and matplotlib (Debian: python3-yaml python3-matplotlib)")
  return()
endif()

add_test(NAME eval_metrics
         COMMAND ${KHEP_EVAL_PYTHON} -m unittest -v test_metrics
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
# mapio reads worlds and maps through khep-sim (--print-world, --print-map).
set_tests_properties(eval_metrics PROPERTIES LABELS eval TIMEOUT 120
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;KHEP_SIM=$<TARGET_FILE:khep-sim>")

add_test(NAME eval_box_2seeds
         COMMAND ${KHEP_EVAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_e2e.py
                 ${CMAKE_BINARY_DIR}/tools/eval/khep-eval ${CMAKE_CURRENT_BINARY_DIR}/e2e)
set_tests_properties(eval_box_2seeds PROPERTIES LABELS eval TIMEOUT 300
                     ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
