# host/app: the pipeline, the configuration, and khepd's command line.
khep_add_test(test_pipeline SOURCES test_pipeline.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_config SOURCES test_config.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_map_file SOURCES test_map_file.cpp
  LIBS khep::app khep::mapping khep::cmocka LABELS host)
khep_add_test(test_ir_calibrate SOURCES test_ir_calibrate.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_khepd_cli SOURCES test_khepd_cli.cpp
  LIBS khep::cmocka LABELS host ARGS $<TARGET_FILE:khepd>)
add_dependencies(test_khepd_cli khepd)
if(TARGET khep::sim_world)
  khep_add_test(test_pipeline_sim SOURCES test_pipeline_sim.cpp
    LIBS khep::app khep::sim_world khep::cmocka LABELS host TIMEOUT 300)
  khep_slow_when_sanitized(test_pipeline_sim)
endif()
khep_add_test(test_keys SOURCES test_keys.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_json_writer SOURCES test_json_writer.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_run_report SOURCES test_run_report.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_tick_meter SOURCES test_tick_meter.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_sim_process SOURCES test_sim_process.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_output_file SOURCES test_output_file.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_scene SOURCES test_scene.cpp
  LIBS khep::app khep::cmocka LABELS host)
khep_add_test(test_mission_picture SOURCES test_mission_picture.cpp
  LIBS khep::app khep::cmocka LABELS host)
