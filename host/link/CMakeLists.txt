# khep::link: the C++ wrapper over common/'s codec (typed messages), the
# records every byte becomes, the port supervisor (SerialLink) and the two
# protocols it runs: the binary session and the stock driver.
add_library(khep_link STATIC
  protocol.cpp
  link.cpp
  record.cpp
  binary_session.cpp
  stock_driver.cpp
  serial_link.cpp)
add_library(khep::link ALIAS khep_link)
target_include_directories(khep_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(khep_link PUBLIC cxx_std_17)
target_link_libraries(khep_link PUBLIC khep::proto khep::host_io
  PRIVATE khep::warnings)
