// Integer-only arenas and IR readings for the localiser's and the SLAM's
// tests: a map of boxes, and each Khepera sensor's ray cast exactly through
// the grid (BeamMap::CastExact, 60 mm) from the true pose, through the
// response curve; `none_raw` when nothing is in range. Portable
// (test_amcl_hash and test_slam_hash run it under qemu-m68k too).
#pragma once

#include <khep/fixed.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/particles.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/mapping/ir_response.hpp"

namespace khep::localisation::testing {

// Inclusive cell ranges.
struct CellBox {
  int x0, y0, x1, y1;
};

// A width x height map of free cells but for the boxes (occupied, 100).
inline mapping::CellMap BoxArena(int width, int height, int32_t resolution_um,
                                 std::initializer_list<CellBox> boxes) {
  mapping::CellMap m;
  m.width = width;
  m.height = height;
  m.resolution_um = resolution_um;
  m.cells.assign(static_cast<size_t>(width) * static_cast<size_t>(height), 0);
  for (const CellBox& b : boxes) {
    for (int y = b.y0; y <= b.y1; y++)
      for (int x = b.x0; x <= b.x1; x++) m.cells[static_cast<size_t>(y) * width + x] = 100;
  }
  return m;
}

inline void ExactScan(const BeamMap& map, const std::vector<IrSensorPose>& sensors,
                      const mapping::IrResponse& curve, const Pose& truth, uint16_t none_raw,
                      uint16_t* raw) {
  const int64_t c = angle32_cos(truth.theta), sn = angle32_sin(truth.theta);
  for (size_t j = 0; j < sensors.size(); j++) {
    const IrSensorPose& s = sensors[j];
    const int32_t sx = truth.x_um + static_cast<int32_t>((c * s.x_um - sn * s.y_um) >> 30);
    const int32_t sy = truth.y_um + static_cast<int32_t>((sn * s.x_um + c * s.y_um) >> 30);
    const int32_t d = map.CastExact(sx, sy, truth.theta + s.theta, 60000);
    raw[j] = d == BeamMap::kNoHit ? none_raw : static_cast<uint16_t>(curve.RawAt(d));
  }
}

}  // namespace khep::localisation::testing
