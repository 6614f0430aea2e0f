# host/io: termios settings, exclusive open, error kinds, hangup, over real
# ptys; atomic file writes in a temporary folder.
khep_add_test(test_serial_port SOURCES test_serial_port.cpp
  LIBS khep::host_io khep::cmocka LABELS host)
khep_add_test(test_atomic_file SOURCES test_atomic_file.cpp
  LIBS khep::host_io khep::cmocka LABELS host)
