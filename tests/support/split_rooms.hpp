// Hand-made rooms and clouds shared by the tests of a cloud's modes and of
// the motion that splits them (test_hypotheses, test_relocalise_state).
#pragma once

#include <cstddef>

#include "khep/localisation/hypotheses.hpp"
#include "khep/mapping/cell_map.hpp"

namespace khep::testing {

// A room at 10 mm cells with 20 mm walls round the edge; `open(x, y)`
// (cells, so cm) says which interior cells are floor.
template <class Open>
mapping::CellMap Room(int w_cm, int h_cm, Open open) {
  mapping::CellMap m;
  m.width = w_cm;
  m.height = h_cm;
  m.resolution_um = 10000;
  m.cells.assign(static_cast<size_t>(w_cm * h_cm), 100);
  for (int y = 2; y < h_cm - 2; y++) {
    for (int x = 2; x < w_cm - 2; x++) {
      if (open(x, y)) m.cells[static_cast<size_t>(y * w_cm + x)] = 0;
    }
  }
  return m;
}

// Two modes with their means at a and b, 55 % and 45 % of the weight.
inline localisation::Hypotheses TwoModes(localisation::Pose a, localisation::Pose b) {
  localisation::Hypotheses h;
  h.count = 2;
  h.modes[0].mean = a;
  h.modes[0].share_q16 = 36000;
  h.modes[1].mean = b;
  h.modes[1].share_q16 = 29536;
  return h;
}

}  // namespace khep::testing
