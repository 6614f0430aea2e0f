// Test helper: worlds built in code (no files), for the physics and sensor
// unit tests.
#pragma once

#include "khep/sim/world.hpp"

namespace khep::sim::testing {

// An empty rectangular arena: interior [0, w] x [0, h] metres inside 20 mm
// walls, 10 mm cells, so the wall faces lie exactly on x = 0, x = w, y = 0
// and y = h.
inline mapping::MapImage BoxMap(double w_m, double h_m) {
  mapping::MapImage m;
  const int b = 2;
  m.resolution_m = 0.01;
  m.width = static_cast<int>(w_m / 0.01 + 0.5) + 2 * b;
  m.height = static_cast<int>(h_m / 0.01 + 0.5) + 2 * b;
  m.origin_x_m = -0.02;
  m.origin_y_m = -0.02;
  m.cells.assign(static_cast<size_t>(m.width) * m.height, mapping::kMapFree);
  for (int iy = 0; iy < m.height; ++iy)
    for (int ix = 0; ix < m.width; ++ix)
      if (ix < b || iy < b || ix >= m.width - b || iy >= m.height - b)
        m.cells[static_cast<size_t>(iy) * m.width + ix] = mapping::kMapOccupied;
  return m;
}

// A box world with every noise source switched off.
inline World QuietBox(double w_m, double h_m, const Pose2& start) {
  World w = MakeWorld(BoxMap(w_m, h_m), start);
  w.slip.wheel_base_sigma = 0;
  w.slip.wheel_scale_sigma = 0;
  w.slip.noise_m_per_sqrt_m = 0;
  w.ir.gain_sigma = 0;
  w.ir.floor_sigma = 0;
  w.ir.mult_noise = 0;
  w.ir.floor_noise = 0;
  w.ambient.mult_noise = 0;
  w.ambient.add_noise = 0;
  return w;
}

}  // namespace khep::sim::testing
