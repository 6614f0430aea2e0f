# host/view: the web view's server, over real loopback sockets.
khep_add_test(test_view_server SOURCES test_view_server.cpp
  LIBS khep::view khep::cmocka LABELS host)
