# khep::hal_fake: the scripted board of the unit tests and the conformance
# program (portable C99; also built for m68k-linux under qemu). Not part of
# the robot build: nothing there links it.
if(KHEP_TARGET STREQUAL "robot")
  return()
endif()
add_library(khep_hal_fake STATIC hal_fake.c)
add_library(khep::hal_fake ALIAS khep_hal_fake)
target_include_directories(khep_hal_fake PUBLIC . ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_features(khep_hal_fake PUBLIC c_std_99)
target_link_libraries(khep_hal_fake PUBLIC khep::proto PRIVATE khep::warnings)
