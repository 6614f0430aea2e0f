# khep::hal_sim: the board inside khep-sim (hal.h on a mailbox the simulator
# fills). Host builds only: it exists to be linked into tools/sim.
if(NOT KHEP_TARGET STREQUAL "host")
  return()
endif()
add_library(khep_hal_sim STATIC hal_sim.c)
add_library(khep::hal_sim ALIAS khep_hal_sim)
target_include_directories(khep_hal_sim PUBLIC . ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_features(khep_hal_sim PUBLIC c_std_99)
target_link_libraries(khep_hal_sim PUBLIC khep::proto PRIVATE khep::warnings)
