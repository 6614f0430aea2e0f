// Test helper: the pil tests' world, an empty 1.5 m box (10 mm cells, 20 mm
// walls) with the robot at (0.4, 0.75) m facing +x, seed 7; quiet = no
// per-reading IR and ambient noise.
#pragma once

#include <cstddef>

#include "khep/sim/world.hpp"

namespace khep::pil::testing {

inline khep::mapping::MapImage BoxMap(double w_m, double h_m) {
  khep::mapping::MapImage m;
  const int b = 2;
  m.resolution_m = 0.01;
  m.width = static_cast<int>(w_m / 0.01 + 0.5) + 2 * b;
  m.height = static_cast<int>(h_m / 0.01 + 0.5) + 2 * b;
  m.origin_x_m = -0.02;
  m.origin_y_m = -0.02;
  m.cells.assign(static_cast<size_t>(m.width) * m.height, khep::mapping::kMapFree);
  for (int iy = 0; iy < m.height; ++iy)
    for (int ix = 0; ix < m.width; ++ix)
      if (ix < b || iy < b || ix >= m.width - b || iy >= m.height - b)
        m.cells[static_cast<size_t>(iy) * m.width + ix] = khep::mapping::kMapOccupied;
  return m;
}

inline khep::sim::World TestWorld(bool quiet) {
  khep::sim::Pose2 start;
  start.x_m = 0.4;
  start.y_m = 0.75;
  khep::sim::World w = khep::sim::MakeWorld(BoxMap(1.5, 1.5), start);
  w.seed = 7;
  if (quiet) {  // readings that stay put while the robot does
    w.ir.mult_noise = 0;
    w.ir.floor_noise = 0;
    w.ambient.mult_noise = 0;
    w.ambient.add_noise = 0;
  }
  return w;
}

}  // namespace khep::pil::testing
