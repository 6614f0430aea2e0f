#include "khep/localisation/beam_map.hpp"

#include <khep/fixed.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "khep/localisation/fx_math.hpp"

namespace khep::localisation {

BeamMap::BeamMap(const mapping::CellMap& map, const BeamMapParams& params,
                 const mapping::IrResponse* curve)
    : params_(params) {
  if (map.width <= 1 || map.height <= 1 || map.resolution_um <= 0 ||
      map.cells.size() != static_cast<size_t>(map.width) * static_cast<size_t>(map.height))
    throw std::invalid_argument("BeamMap: empty map or cells.size() != width * height");
  if (params.dir_bits < 4 || params.dir_bits > 10)
    throw std::invalid_argument("BeamMap: dir_bits must be 4..10");
  if (params.max_range_um <= 0 || params.max_range_um > 1000000)
    throw std::invalid_argument("BeamMap: max_range_um must be in (0, 1 m]");
  if (params.cone_rays < 1 || params.cone_rays > 15 || (params.cone_rays > 1 && !curve) ||
      params.cone_half_mdeg < 0 || params.cone_half_mdeg > 45000 ||
      params.cone_reach_um < params.max_range_um)
    throw std::invalid_argument(
        "BeamMap: cone needs 1..15 rays, a half-angle of 0..45 deg, "
        "cone_reach_um >= max_range_um and a response curve");
  width_ = map.width;
  height_ = map.height;
  resolution_um_ = map.resolution_um;
  origin_x_um_ = map.origin_x_um;
  origin_y_um_ = map.origin_y_um;
  inv_res_q32_ = ((int64_t{1} << 32) + resolution_um_ / 2) / resolution_um_;
  max_range_um_ = params.max_range_um;
  table_range_um_ = max_range_um_ + resolution_um_;
  lut_shift_ = 0;
  const int32_t reach =
      params.cone_rays > 1 ? std::max(table_range_um_, params.cone_reach_um) : table_range_um_;
  while ((reach >> lut_shift_) > 65535) lut_shift_++;
  dir_shift_ = 32 - params.dir_bits;
  dir_round_ = 1u << (dir_shift_ - 1);
  plane_ = static_cast<size_t>(width_) * static_cast<size_t>(height_);
  occ_.resize(plane_);
  for (size_t i = 0; i < plane_; i++)
    occ_[i] = map.cells[i] >= params.occupied_min && map.cells[i] <= 100;
  if (params.close_wall_gaps) {
    std::vector<uint8_t> grown = occ_;
    for (int32_t y = 0; y < height_; y++) {
      for (int32_t x = 0; x < width_; x++) {
        const size_t i = static_cast<size_t>(y) * width_ + x;
        if (map.cells[i] != 255) continue;
        for (int dy = -1; dy <= 1 && !grown[i]; dy++)
          for (int dx = -1; dx <= 1; dx++)
            if (Occupied(x + dx, y + dy)) grown[i] = 1;
      }
    }
    occ_ = std::move(grown);
  }
  BuildFreeSpace(map);
  BuildTable(curve);
}

void BeamMap::BuildFreeSpace(const mapping::CellMap& map) {
  free_.assign(plane_, 0);
  for (size_t i = 0; i < plane_; i++)
    free_[i] = map.cells[i] == 0 || (params_.unknown_is_floor && map.cells[i] == 255);
  // Knock out every cell whose centre lies within clearance of an obstacle
  // cell (nearest point of the obstacle square).
  const int64_t c = params_.clearance_um;
  const int64_t r = resolution_um_;
  const int32_t reach = static_cast<int32_t>((c + r - 1) / r);
  for (int32_t oy = 0; oy < height_; oy++) {
    for (int32_t ox = 0; ox < width_; ox++) {
      if (!occ_[static_cast<size_t>(oy) * width_ + ox]) continue;
      for (int32_t dy = -reach; dy <= reach; dy++) {
        for (int32_t dx = -reach; dx <= reach; dx++) {
          const int32_t x = ox + dx, y = oy + dy;
          if (x < 0 || y < 0 || x >= width_ || y >= height_) continue;
          // Centre-to-square distance: |d| cells minus half a cell, per axis.
          const int64_t ex = std::max<int64_t>(0, std::abs(dx) * r - r / 2);
          const int64_t ey = std::max<int64_t>(0, std::abs(dy) * r - r / 2);
          if (ex * ex + ey * ey < c * c) free_[static_cast<size_t>(y) * width_ + x] = 0;
        }
      }
    }
  }
  free_cells_.clear();
  for (size_t i = 0; i < plane_; i++)
    if (free_[i] && map.cells[i] == 0) free_cells_.push_back(static_cast<uint32_t>(i));
}

void BeamMap::BuildTable(const mapping::IrResponse* curve) {
  if (params_.cone_rays <= 1) {
    CastPlanes(table_range_um_, &lut_);
    return;
  }
  // Cone: combine single-ray planes cast to cone_reach_um.
  std::vector<uint16_t> single;
  const int64_t reach = std::max(table_range_um_, params_.cone_reach_um);
  CastPlanes(reach, &single);
  const int dirs = 1 << params_.dir_bits;
  const int n = params_.cone_rays;
  const uint32_t half = Angle32FromMdeg(params_.cone_half_mdeg);
  const uint32_t step = 1u << dir_shift_;
  int offset[15];
  int64_t cos_q30[15], weight_q16[15], weight_sum = 0;
  for (int j = 0; j < n; j++) {
    // Offset in heading steps, rounded; weight exp(-2 (a / half)^2) at the
    // rounded angle a.
    const int64_t a = -static_cast<int64_t>(half) + 2 * static_cast<int64_t>(half) * j / (n - 1);
    offset[j] = static_cast<int>((a >= 0 ? a + step / 2 : a - static_cast<int64_t>(step / 2)) /
                                 static_cast<int64_t>(step));
    const int64_t ar = static_cast<int64_t>(offset[j]) * step;
    cos_q30[j] = angle32_cos(static_cast<uint32_t>(ar));
    const int64_t u_q16 = half == 0 ? 0 : (ar * 65536) / static_cast<int64_t>(half);  // a / half
    const int64_t e = -((((2 * u_q16 * u_q16) >> 16) * fx::kLog2E) >> 16);
    weight_q16[j] = fx::Exp2Neg(e < INT32_MIN ? INT32_MIN : static_cast<q16_16_t>(e)) >> 16;
    weight_sum += weight_q16[j];
  }
  const int32_t far = curve->points().back().raw;
  const uint16_t saturated = static_cast<uint16_t>(table_range_um_ >> lut_shift_);
  const uint16_t single_none = static_cast<uint16_t>(reach >> lut_shift_);
  lut_.assign(plane_ * static_cast<size_t>(dirs), saturated);
  for (int k = 0; k < dirs; k++) {
    uint16_t* plane = lut_.data() + static_cast<size_t>(k) * plane_;
    for (size_t c = 0; c < plane_; c++) {
      if (occ_[c]) {
        plane[c] = 0;
        continue;
      }
      int64_t signal_q16 = 0;
      for (int j = 0; j < n; j++) {
        const uint16_t r = single[static_cast<size_t>((k + offset[j]) & (dirs - 1)) * plane_ + c];
        if (r >= single_none) continue;
        const int64_t along = ((static_cast<int64_t>(r) << lut_shift_) * cos_q30[j]) >> 30;
        const int64_t sig = curve->RawAt(static_cast<int32_t>(along)) - far;
        if (sig > 0) signal_q16 += sig * weight_q16[j];
      }
      if (signal_q16 <= 0) continue;
      const int64_t mean = (signal_q16 + weight_sum / 2) / weight_sum;  // counts
      if (mean <= 0) continue;
      const int32_t d = curve->DistanceAt(static_cast<int32_t>(far + mean));
      if (d < table_range_um_) plane[c] = static_cast<uint16_t>(d >> lut_shift_);
    }
  }
}

void BeamMap::CastPlanes(int64_t limit, std::vector<uint16_t>* planes) const {
  const int dirs = 1 << params_.dir_bits;
  std::vector<uint16_t>& lut = *planes;
  lut.assign(plane_ * static_cast<size_t>(dirs), 0);
  const uint16_t saturated = static_cast<uint16_t>(limit >> lut_shift_);
  for (int k = 0; k < dirs; k++) {
    const uint32_t heading = static_cast<uint32_t>(k) << dir_shift_;
    const int64_t cx = angle32_cos(heading), cy = angle32_sin(heading);  // Q30
    // Ray length per cell crossed along each axis; from a cell centre the
    // first boundary is half of it away.
    const int64_t inf = INT64_MAX / 4;
    const int64_t tdx = cx == 0 ? inf : (static_cast<int64_t>(resolution_um_) << 30) / std::abs(cx);
    const int64_t tdy = cy == 0 ? inf : (static_cast<int64_t>(resolution_um_) << 30) / std::abs(cy);
    const int32_t sx = cx > 0 ? 1 : -1, sy = cy > 0 ? 1 : -1;
    uint16_t* plane = lut.data() + static_cast<size_t>(k) * plane_;
    for (int32_t iy = 0; iy < height_; iy++) {
      for (int32_t ix = 0; ix < width_; ix++) {
        uint16_t out = saturated;
        if (occ_[static_cast<size_t>(iy) * width_ + ix]) {
          out = 0;
        } else {
          const int64_t t = MarchToWall({ix, iy, tdx / 2, tdy / 2, tdx, tdy, sx, sy}, limit);
          if (t >= 0) out = static_cast<uint16_t>(t >> lut_shift_);
        }
        plane[static_cast<size_t>(iy) * width_ + ix] = out;
      }
    }
  }
}

int32_t BeamMap::CastExact(int32_t x_um, int32_t y_um, uint32_t heading, int32_t limit_um) const {
  const int64_t px = static_cast<int64_t>(x_um) - origin_x_um_;
  const int64_t py = static_cast<int64_t>(y_um) - origin_y_um_;
  const int64_t r = resolution_um_;
  auto floor_div = [](int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); };
  int64_t x = floor_div(px, r), y = floor_div(py, r);
  if (Occupied(x, y)) return 0;
  const int64_t cx = angle32_cos(heading), cy = angle32_sin(heading);
  const int64_t inf = INT64_MAX / 4;
  const int32_t sx = cx > 0 ? 1 : -1, sy = cy > 0 ? 1 : -1;
  const int64_t tdx = cx == 0 ? inf : (r << 30) / std::abs(cx);
  const int64_t tdy = cy == 0 ? inf : (r << 30) / std::abs(cy);
  const int64_t bx = cx > 0 ? (x + 1) * r - px : px - x * r;  // to the first boundary, um
  const int64_t by = cy > 0 ? (y + 1) * r - py : py - y * r;
  const int64_t tmx = cx == 0 ? inf : (bx << 30) / std::abs(cx);
  const int64_t tmy = cy == 0 ? inf : (by << 30) / std::abs(cy);
  // A wall exactly at limit_um is a hit.
  const int64_t t = MarchToWall({x, y, tmx, tmy, tdx, tdy, sx, sy}, int64_t{limit_um} + 1);
  return t < 0 ? kNoHit : static_cast<int32_t>(t);
}

int64_t BeamMap::MarchToWall(Ray r, int64_t stop_um) const {
  for (;;) {
    int64_t t;
    if (r.tmx < r.tmy) {
      t = r.tmx;
      r.tmx += r.tdx;
      r.x += r.sx;
    } else {
      t = r.tmy;
      r.tmy += r.tdy;
      r.y += r.sy;
    }
    if (t >= stop_um) return -1;
    if (Occupied(r.x, r.y)) return t;
  }
}

Pose BeamMap::SampleFree(Rng* rng) const {
  const uint32_t cell = free_cells_[rng->Below(static_cast<uint32_t>(free_cells_.size()))];
  const int32_t ix = static_cast<int32_t>(cell % static_cast<uint32_t>(width_));
  const int32_t iy = static_cast<int32_t>(cell / static_cast<uint32_t>(width_));
  Pose p;
  p.x_um = origin_x_um_ + ix * resolution_um_ +
           static_cast<int32_t>(rng->Below(static_cast<uint32_t>(resolution_um_)));
  p.y_um = origin_y_um_ + iy * resolution_um_ +
           static_cast<int32_t>(rng->Below(static_cast<uint32_t>(resolution_um_)));
  p.theta = rng->Next();
  return p;
}

Pose BeamMap::SampleNear(const Pose& c, int32_t sd_xy_um, int64_t sd_theta_urad, Rng* rng) const {
  for (int k = 0; k < 8; k++) {
    Pose p;
    p.x_um =
        static_cast<int32_t>(c.x_um + ((static_cast<int64_t>(rng->Normal()) * sd_xy_um) >> 16));
    p.y_um =
        static_cast<int32_t>(c.y_um + ((static_cast<int64_t>(rng->Normal()) * sd_xy_um) >> 16));
    const int64_t dt = (static_cast<int64_t>(rng->Normal()) * sd_theta_urad) >> 16;
    p.theta = c.theta + static_cast<uint32_t>(Angle32FromUrad(dt));
    if (IsFree(p.x_um, p.y_um)) return p;
  }
  return SampleFree(rng);
}

}  // namespace khep::localisation
