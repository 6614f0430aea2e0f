# host/io: termios settings, exclusive open, error kinds, hangup; over real ptys.
khep_add_test(test_serial_port SOURCES test_serial_port.cpp
  LIBS khep::host_io khep::cmocka LABELS host)
