#include "khep/mapping/ir_inverse_model.hpp"

#include <khep/fixed.h>

#include <algorithm>

namespace khep::mapping {

namespace {
// Milli-degrees to angle32 (2^32 / 360000 per milli-degree), rounded.
uint32_t Angle32FromMdeg(int32_t mdeg) {
  const int64_t a =
      (static_cast<int64_t>(mdeg) * 4294967296LL + (mdeg >= 0 ? 180000 : -180000)) / 360000;
  return static_cast<uint32_t>(a);
}
}  // namespace

int IntegrateIrReading(OccupancyGrid* grid, const PoseFx& s, int32_t distance_um,
                       const IrInverseParams& p) {
  const int32_t res = grid->resolution_um();
  const int32_t band = p.hit_band_um > 0 ? p.hit_band_um : res;
  const bool hit = distance_um >= 0 && distance_um <= p.max_range_um;
  const int32_t free_limit = hit ? std::max(0, distance_um - band / 2) : p.reliable_range_um;
  const int32_t outer = hit ? distance_um + band / 2 : p.reliable_range_um;

  // Unit vector of the heading and cone cosines, Q2.30.
  const int64_t ux = angle32_cos(s.theta), uy = angle32_sin(s.theta);
  const int64_t cos_free = angle32_cos(Angle32FromMdeg(p.free_half_angle_mdeg));
  const int64_t cos_hit = angle32_cos(Angle32FromMdeg(p.hit_half_angle_mdeg));

  const CellIndex lo = grid->CellAt(s.x_um - outer, s.y_um - outer);
  const CellIndex hi = grid->CellAt(s.x_um + outer, s.y_um + outer);
  const int64_t free2 = static_cast<int64_t>(free_limit) * free_limit;
  const int64_t outer2 = static_cast<int64_t>(outer) * outer;
  const int64_t inner2 = hit ? free2 : outer2;
  int n = 0;
  for (int32_t iy = lo.y; iy <= hi.y; iy++) {
    for (int32_t ix = lo.x; ix <= hi.x; ix++) {
      int32_t cx, cy;
      grid->CellCentreUm({ix, iy}, &cx, &cy);
      const int64_t vx = static_cast<int64_t>(cx) - s.x_um;
      const int64_t vy = static_cast<int64_t>(cy) - s.y_um;
      const int64_t r2 = vx * vx + vy * vy;
      if (r2 > outer2) continue;
      if (2 * r2 <= static_cast<int64_t>(res) * res / 2) {  // the sensor's own cell
        if (r2 < inner2) {
          grid->ApplyMiss({ix, iy});
          n++;
        }
        continue;
      }
      // Inside a cone of half-angle a iff v.u >= |v| cos a: compared squared,
      // with v scaled to 16 um units so the products fit in 64 bits.
      const int64_t dot = ((vx >> 4) * ux + (vy >> 4) * uy) >> 15;  // Q15 of 16 um
      if (dot <= 0) continue;
      const int64_t v2 = (r2 >> 8);    // (16 um)^2 units
      const int64_t dot2 = dot * dot;  // Q30
      auto inside = [&](int64_t cos_q30) {
        const int64_t c = cos_q30 >> 15;  // Q15
        return dot2 >= v2 * c * c;
      };
      if (r2 < inner2) {
        if (inside(cos_free)) {
          grid->ApplyMiss({ix, iy});
          n++;
        }
      } else if (hit && inside(cos_hit)) {
        grid->ApplyHit({ix, iy});
        n++;
      }
    }
  }
  return n;
}

}  // namespace khep::mapping
