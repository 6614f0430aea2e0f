# host/link: the protocol wrapper against the fixtures, stock reply parsing,
# and SerialLink over real pseudo-terminals against in-test peers.
khep_add_test(test_protocol SOURCES test_protocol.cpp
  LIBS khep::link khep::cmocka LABELS host)
find_package(Threads REQUIRED)
khep_add_test(test_serial_link SOURCES test_serial_link.cpp
  LIBS khep::link Threads::Threads khep::cmocka LABELS host TIMEOUT 120)
