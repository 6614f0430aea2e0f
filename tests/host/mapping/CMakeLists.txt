# host/mapping: occupancy grid, IR inverse model and response curve, map files,
# the mapper.
khep_add_test(test_occupancy_grid SOURCES test_occupancy_grid.cpp
  LIBS khep::mapping khep::cmocka LABELS host)
find_package(ZLIB REQUIRED)  # test_map_io writes its own PNG files
khep_add_test(test_map_io SOURCES test_map_io.cpp
  LIBS khep::mapping khep::cmocka ZLIB::ZLIB LABELS host)
khep_add_test(test_mapper SOURCES test_mapper.cpp
  LIBS khep::mapping khep::cmocka LABELS host)
