# host/link: the protocol wrapper against the fixtures, stock reply parsing,
# and SerialLink over real pseudo-terminals against in-test peers.
khep_add_test(test_protocol SOURCES test_protocol.cpp
  LIBS khep::link khep::cmocka LABELS host)
