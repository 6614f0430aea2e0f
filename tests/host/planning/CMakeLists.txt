# tests/host/planning: costmap, A* / jump point search, the radix heap,
# smoothing, tour.
khep_add_test(test_costmap SOURCES test_costmap.cpp
  LIBS khep::planning khep::mapping khep::cmocka LABELS host)
# test_astar and test_smooth run every search on many random grids: about
# 20 s each under ASan alone, a minute beside the other tests, so their
# timeouts leave room for a busy machine and the sanitize preset runs them
# with --slow only (the host preset runs them in CI).
khep_add_test(test_astar SOURCES test_astar.cpp
  LIBS khep::planning khep::cmocka LABELS host TIMEOUT 400)
khep_add_test(test_radix_heap SOURCES test_radix_heap.cpp
  LIBS khep::planning khep::cmocka LABELS host)
khep_add_test(test_smooth SOURCES test_smooth.cpp
  LIBS khep::planning khep::cmocka LABELS host TIMEOUT 400)
khep_slow_when_sanitized(test_astar test_smooth)
khep_test_cost(HOST 28 TESTS test_smooth)
khep_add_test(test_tour SOURCES test_tour.cpp
  LIBS khep::planning khep::cmocka LABELS host)
khep_add_test(test_coastal SOURCES test_coastal.cpp
  LIBS khep::planning khep::cmocka LABELS host)
