# khep::host_io: the serial port (termios only: raw 8N2, exclusive open,
# non-blocking), pseudo-terminal helpers and atomic file writes. Depends on
# nothing of khep.
add_library(khep_host_io STATIC
  atomic_file.cpp
  serial_port.cpp
  pty.cpp)
add_library(khep::host_io ALIAS khep_host_io)
target_include_directories(khep_host_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_host_io PUBLIC cxx_std_17)
target_link_libraries(khep_host_io PRIVATE khep::warnings)
