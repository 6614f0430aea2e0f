# khep::localisation: fixed-point Monte Carlo localisation (odometry motion
# model, IR beam model on a precomputed ray table, KLD-sampling, augmented
# MCL, low-variance resampling). Integer-only in every file of this folder.
include(${CMAKE_CURRENT_SOURCE_DIR}/sources.cmake)
add_library(khep_localisation STATIC ${KHEP_LOCALISATION_SOURCES})
add_library(khep::localisation ALIAS khep_localisation)
target_include_directories(khep_localisation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_localisation PUBLIC cxx_std_17)
target_link_libraries(khep_localisation PUBLIC khep::mapping khep::fixed khep::pose PRIVATE khep::warnings)
# khep-loc-eval and its trial harness (scored against the simulator's
# ground truth) live in tools/eval/loc.
