// The 0.6 x 0.4 m room (10 mm cells, 20 mm walls) and the small filter
// that test_scan_gate and test_ir_floor run their localiser in.
#pragma once

#include <cstddef>

#include "khep/localisation/localiser.hpp"
#include "khep/mapping/cell_map.hpp"

namespace khep::localisation::testing {

inline mapping::CellMap SmallRoom() {
  mapping::CellMap m;
  m.width = 60;
  m.height = 40;
  m.resolution_um = 10000;
  m.cells.assign(60 * 40, 0);
  for (int y = 0; y < 40; y++) {
    for (int x = 0; x < 60; x++) {
      if (x < 2 || y < 2 || x > 57 || y > 37) m.cells[static_cast<size_t>(y) * 60 + x] = 100;
    }
  }
  return m;
}

inline LocaliserConfig SmallRoomConfig() {
  LocaliserConfig c;
  c.filter.n_min = 60;
  c.filter.n_max = 300;
  c.filter.seed = 7;
  c.beam_map.dir_bits = 6;
  return c;
}

}  // namespace khep::localisation::testing
