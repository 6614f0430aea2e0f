# Measuring programs for khep::localisation in the simulator (khep::sim,
# tools/sim); added by tools/eval/CMakeLists.txt.
#   khep_loc_trial   one seeded trial: sim robot + driver + odometry + Localiser
#   khep-loc-eval    the issue's accuracy figures over seeds (see loc_eval.cpp)
add_library(khep_loc_trial STATIC loc_trial.cpp)
add_library(khep::loc_trial ALIAS khep_loc_trial)
target_include_directories(khep_loc_trial PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(khep_loc_trial PUBLIC khep::localisation khep::sim khep::odom khep::fixed PRIVATE khep::warnings)

add_executable(khep-loc-eval loc_eval.cpp)
target_link_libraries(khep-loc-eval PRIVATE khep_loc_trial khep::sim_world khep::warnings)
khep_not_for_fast_tests(khep-loc-eval khep_loc_trial)
