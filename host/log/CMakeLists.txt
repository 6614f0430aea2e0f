# khep::log: the .klog writer and reader, ReplayLink (a log as a link),
# `log info` summaries, CSV / TUM export and the MCAP writer.
add_library(khep_log STATIC
  klog.cpp
  input_record.cpp
  replay_link.cpp
  log_summary.cpp
  export.cpp
  mcap_writer.cpp)
add_library(khep::log ALIAS khep_log)
target_include_directories(khep_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_log PUBLIC cxx_std_17)
find_package(Threads REQUIRED)
target_link_libraries(khep_log PUBLIC khep::link PRIVATE Threads::Threads khep::warnings)
