# khepd: the daemon. khep_app holds everything but main() (pipeline,
# configuration, commands), so tests link the same code the program runs.
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(khep_app STATIC
  khepd_config.cpp
  ir_model_config.cpp
  lamp_model_config.cpp
  explore_config.cpp
  world_info.cpp
  map_file.cpp
  sim_truth.cpp
  pipeline.cpp
  ir_calibrate.cpp
  scene.cpp
  mcap_export.cpp
  replay.cpp
  key_input.cpp
  sim_process.cpp
  json_writer.cpp
  run_report.cpp
  tick_meter.cpp
  run_loop.cpp
  output_file.cpp
  bitmap_font.cpp
  mission_picture.cpp
  localisability_files.cpp
  view_frame.cpp
  live_view.cpp
  replay_view.cpp
  commands.cpp)
add_library(khep::app ALIAS khep_app)
target_include_directories(khep_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_app PUBLIC cxx_std_17)
target_compile_definitions(khep_app PRIVATE KHEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(khep_app
  PUBLIC khep::log khep::link khep::host_io khep::odom khep::localisation khep::slam khep::mapping
         khep::task khep::control khep::state khep::pose khep::view
  PRIVATE khep::world yaml-cpp khep::warnings)

# The mission picture's palette (mission_palette.txt, which khep-eval reads
# too) built into khepd as a string: editing it reconfigures and rebuilds.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/mission_palette.txt)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/mission_palette.txt KHEP_MISSION_PALETTE)
configure_file(mission_palette.inc.in ${CMAKE_CURRENT_BINARY_DIR}/generated/mission_palette.inc
               @ONLY)
target_include_directories(khep_app PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

add_executable(khepd khepd_main.cpp)
target_link_libraries(khepd PRIVATE khep::app CLI11::CLI11 khep::warnings)
khep_cli11_sources(khepd_main.cpp)
