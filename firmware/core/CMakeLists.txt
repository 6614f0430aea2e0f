# khep::fw_core: the portable firmware core (C99, no heap, no float, no #if in
# .c files). Built for every target; a board (hal/khepera2, hal/sim, hal/fake)
# provides the hal.h functions it calls, so link exactly one board with it.
add_library(khep_fw_core STATIC
  src/fw.c
  src/fw_cmd.c
  src/fw_odom.c
  src/fw_tx.c
  src/fw_wheels.c)
add_library(khep::fw_core ALIAS khep_fw_core)
target_include_directories(khep_fw_core
  PUBLIC include ${CMAKE_CURRENT_SOURCE_DIR}/../hal
  PRIVATE src)
target_compile_features(khep_fw_core PUBLIC c_std_99)
target_link_libraries(khep_fw_core PUBLIC khep::proto PRIVATE khep::warnings)
# The shared odometry (khep/odom.h) and the fixed-point it uses.
target_link_libraries(khep_fw_core PUBLIC khep::odom khep::fixed)
