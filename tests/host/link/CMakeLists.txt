# host/link: the protocol wrapper against the fixtures, stock reply parsing,
# each protocol alone against a fake supervisor, and SerialLink over real
# pseudo-terminals against in-test peers.
khep_add_test(test_protocol SOURCES test_protocol.cpp
  LIBS khep::link khep::cmocka LABELS host)
khep_add_test(test_binary_session SOURCES test_binary_session.cpp
  LIBS khep::link khep::cmocka LABELS host)
khep_add_test(test_stock_driver SOURCES test_stock_driver.cpp
  LIBS khep::link khep::cmocka LABELS host)
find_package(Threads REQUIRED)
khep_add_test(test_serial_link SOURCES test_serial_link.cpp
  LIBS khep::link Threads::Threads khep::cmocka LABELS host TIMEOUT 120)
khep_add_test(test_link_faults SOURCES test_link_faults.cpp
  LIBS khep::link khep::cmocka LABELS host TIMEOUT 60)
