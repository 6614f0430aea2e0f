#include "beam_map.hpp"

#include <khep/fixed.h>

#include <algorithm>
#include <stdexcept>

namespace khep::localisation {

BeamMap::BeamMap(const mapping::CellMap& map, const BeamMapParams& params) : params_(params) {
  if (map.width <= 1 || map.height <= 1 || map.resolution_um <= 0 ||
      map.cells.size() != static_cast<size_t>(map.width) * static_cast<size_t>(map.height))
    throw std::invalid_argument("BeamMap: empty map or cells.size() != width * height");
  if (params.dir_bits < 4 || params.dir_bits > 10)
    throw std::invalid_argument("BeamMap: dir_bits must be 4..10");
  if (params.max_range_um <= 0 || params.max_range_um > 1000000)
    throw std::invalid_argument("BeamMap: max_range_um must be in (0, 1 m]");
  width_ = map.width;
  height_ = map.height;
  resolution_um_ = map.resolution_um;
  origin_x_um_ = map.origin_x_um;
  origin_y_um_ = map.origin_y_um;
  inv_res_q32_ = ((int64_t{1} << 32) + resolution_um_ / 2) / resolution_um_;
  max_range_um_ = params.max_range_um;
  table_range_um_ = max_range_um_ + resolution_um_;
  lut_shift_ = 0;
  while ((table_range_um_ >> lut_shift_) > 65535) lut_shift_++;
  dir_shift_ = 32 - params.dir_bits;
  dir_round_ = 1u << (dir_shift_ - 1);
  plane_ = static_cast<size_t>(width_) * static_cast<size_t>(height_);
  occ_.resize(plane_);
  for (size_t i = 0; i < plane_; i++)
    occ_[i] = map.cells[i] >= params.occupied_min && map.cells[i] <= 100;
  BuildFreeSpace(map);
  BuildTable();
}

void BeamMap::BuildFreeSpace(const mapping::CellMap& map) {
  free_.assign(plane_, 0);
  for (size_t i = 0; i < plane_; i++) free_[i] = map.cells[i] == 0;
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
    if (free_[i]) free_cells_.push_back(static_cast<uint32_t>(i));
}

void BeamMap::BuildTable() {
  const int dirs = 1 << params_.dir_bits;
  lut_.assign(plane_ * static_cast<size_t>(dirs), 0);
  const int64_t limit = table_range_um_;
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
    uint16_t* plane = lut_.data() + static_cast<size_t>(k) * plane_;
    for (int32_t iy = 0; iy < height_; iy++) {
      for (int32_t ix = 0; ix < width_; ix++) {
        uint16_t out = saturated;
        if (occ_[static_cast<size_t>(iy) * width_ + ix]) {
          out = 0;
        } else {
          int64_t tmx = tdx / 2, tmy = tdy / 2;
          int32_t x = ix, y = iy;
          for (;;) {
            int64_t t;
            if (tmx < tmy) {
              t = tmx;
              tmx += tdx;
              x += sx;
            } else {
              t = tmy;
              tmy += tdy;
              y += sy;
            }
            if (t >= limit) break;
            if (Occupied(x, y)) {
              out = static_cast<uint16_t>(t >> lut_shift_);
              break;
            }
          }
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
  int64_t tmx = cx == 0 ? inf : (bx << 30) / std::abs(cx);
  int64_t tmy = cy == 0 ? inf : (by << 30) / std::abs(cy);
  for (;;) {
    int64_t t;
    if (tmx < tmy) {
      t = tmx;
      tmx += tdx;
      x += sx;
    } else {
      t = tmy;
      tmy += tdy;
      y += sy;
    }
    if (t > limit_um) return kNoHit;
    if (Occupied(x, y)) return static_cast<int32_t>(t);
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

}  // namespace khep::localisation
