// Integer-only IR readings for localiser tests: each Khepera sensor's ray
// cast exactly through the grid (BeamMap::CastExact, 60 mm) from the true
// pose, through the response curve; `none_raw` when nothing is in range.
// Portable (test_amcl_hash runs it under qemu-m68k too).
#pragma once

#include <khep/fixed.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/particles.hpp"
#include "khep/mapping/ir_response.hpp"

namespace khep::localisation::testing {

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
