# host/world: the world file format, its loader and checks, the arena grid.
khep_add_test(test_world_io SOURCES test_world_io.cpp
  LIBS khep::world khep::cmocka LABELS host)
