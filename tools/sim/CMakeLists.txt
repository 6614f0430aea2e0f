# khep-sim: a simulated Khepera II on a pseudo-terminal (DESIGN.md 7).
#
#   khep::sim        physics and sensors (no I/O, no clock) in a khep::world
#   khep::sim_world  the world file loader (khep::world, host/world) under the
#                    name the simulator's users link
#   khep::sim_app    pty, UART timing, firmware core + hal/sim, stock protocol
#                    (+ ROM and --image on khep::sim_pil when built), ground
#                    truth, the command line (reusable by khep-eval)
#   khep-sim         main.cpp only
if(NOT TARGET khep::world)
  message(STATUS "tools/sim: khep::world not available, khep-sim not built")
  return()
endif()
add_library(khep_sim STATIC
  src/rng.cpp
  src/ir_model.cpp
  src/kidnap.cpp
  src/robot.cpp)
add_library(khep::sim ALIAS khep_sim)
target_include_directories(khep_sim PUBLIC include)
target_compile_features(khep_sim PUBLIC cxx_std_17)
target_link_libraries(khep_sim PUBLIC khep::world khep::mapping khep::pose PRIVATE khep::warnings)

add_library(khep_sim_world INTERFACE)
add_library(khep::sim_world ALIAS khep_sim_world)
target_link_libraries(khep_sim_world INTERFACE khep::sim khep::world)

# Processor in the loop (khep::sim_pil, needs libunicorn-dev and khep::srec).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/pil/CMakeLists.txt)
  add_subdirectory(pil)
endif()

if(TARGET khep::fw_core AND TARGET khep::hal_sim)
  add_library(khep_sim_app STATIC
    src/pty.cpp
    src/link_faults.cpp
    src/stock.cpp
    src/ground_truth.cpp
    src/robot_code.cpp
    src/ir_table.cpp
    src/runner.cpp
    src/options.cpp)
  add_library(khep::sim_app ALIAS khep_sim_app)
  target_link_libraries(khep_sim_app
    PUBLIC khep::sim khep::sim_world
    PRIVATE khep::fw_core khep::hal_sim khep::proto khep::warnings)
  khep_cli11_sources(src/options.cpp)
  if(TARGET khep::sim_pil)
    target_sources(khep_sim_app PRIVATE src/robot_code_pil.cpp)
    target_link_libraries(khep_sim_app PRIVATE khep::sim_pil)
  else()
    target_sources(khep_sim_app PRIVATE src/robot_code_nopil.cpp)
  endif()

  add_executable(khep-sim main.cpp)
  target_link_libraries(khep-sim PRIVATE khep::sim_app khep::warnings)
endif()
