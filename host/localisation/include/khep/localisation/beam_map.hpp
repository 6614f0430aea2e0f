// The map as the IR beam model sees it: a precomputed table of ray lengths.
//
// For every cell centre and each of 2^dir_bits headings the table holds the
// distance to the first occupied cell along that heading (exact integer
// grid traversal, Amanatides and Woo, "A fast voxel traversal algorithm for
// ray tracing", Eurographics 1987), saturated at the table range. A beam from
// any point is then answered in O(1): bilinear interpolation between the four
// surrounding cell centres for the nearest tabulated heading.
//
// Why this and not a distance field or per-cell occupancy: the IR range is
// only ~12 cells, but there are 8 beams per particle and up to 10^4 particles
// per update, and every lookup must be integer. Stepping through occupancy
// costs ~12 dependent steps per beam and sphere tracing a distance field 3-6;
// the table costs four loads from two adjacent rows. Bilinear interpolation
// is exact for a flat wall seen by all four corner rays (the range is then an
// affine function of the origin), so the remaining error comes from the
// heading quantisation (+-pi / 2^dir_bits) and from corners; the tests
// measure it against the exact cast. Memory: 2 bytes * cells * 2^dir_bits
// (15 MB for the 1 x 1.5 m arena at 5 mm with 128 headings), built once.
//
// Also here: which cells are free space for a particle (free in the map and
// at least clearance_um away from any occupied cell), and a uniform sampler
// over that space for global localisation and augmented-MCL injection.
// Immutable after construction, so one BeamMap can serve several filters.
#pragma once

#include <cstdint>
#include <vector>

#include "khep/localisation/particles.hpp"
#include "khep/localisation/rng.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/mapping/ir_response.hpp"

namespace khep::localisation {

struct BeamMapParams {
  int32_t max_range_um = 60000;  // the longest beam the model asks about
  int dir_bits = 7;              // 2^dir_bits tabulated headings, 4..10
  // A particle's centre must be this far from occupied cells (the robot is
  // 70 mm across; a little less than its radius allows for map error).
  int32_t clearance_um = 25000;
  // Cells with a map value in [occupied_min, 100] are obstacles (100 in a
  // trinary map; 65 matches map_server's occupied_thresh for scale maps).
  uint8_t occupied_min = 65;
  // For a map khepd built (app/map_file.hpp), which leaves floor the IR
  // never saw unknown (255), the floor under the start pose among it, and
  // walls with gaps where the IR missed cells. Both off for a drawn map
  // (its unknown cells lie beyond closed walls), so its table is unchanged.
  //
  // unknown_is_floor: an unknown cell at clearance from obstacles is free
  // space for a particle (IsFree), but never drawn by the samplers, which
  // keep to free cells (so global localisation and injection stay off the
  // unknown beyond the walls). Off, a particle at the true pose on unseen
  // floor loses to every one on seen floor (not_free_log2 per update).
  bool unknown_is_floor = false;
  // close_wall_gaps: an unknown cell with an obstacle among its 8
  // neighbours is an obstacle. A built wall is a line of cells seen from one
  // side, unknown behind it; where the IR missed cells of it, a beam would
  // pass through into the unknown and read "no wall" where there is one.
  // Unknown cells away from walls still let beams through.
  bool close_wall_gaps = false;
  // The sensor's cone. 1: each entry is the single ray along the heading.
  // n > 1: n rays spread evenly over +-cone_half_mdeg with Gaussian weights
  // (sigma = half a half-cone), each ray's hit distance projected on the
  // axis and turned into reflected signal through the response curve; the
  // entry is the distance at which a flat wall square to the sensor would
  // give the weighted mean signal: what makes corners and oblique walls
  // read nearer than the axis ray says. Off-axis rays use the nearest
  // tabulated heading. Needs the curve (BeamMap constructor). The cone's
  // width is UNCERTAIN (hardware sheet section 1, "Field of view"): rnr-sdk,
  // the one driver for the real robot that states it, uses 30 deg; KiKS
  // casts 7 rays over +-60 deg and Michel's simulator 3 narrow beams.
  // khepd takes rnr-sdk's (LocaliserConfig; ir_model.cone_deg in its config).
  int cone_rays = 1;
  int32_t cone_half_mdeg = 15000;
  int32_t cone_reach_um = 110000;  // rays are cast this far (the signal ends near 100 mm)
};

class BeamMap {
 public:
  static constexpr int32_t kNoHit = INT32_MAX;

  // Throws std::invalid_argument for an empty map or bad parameters (a
  // cone without a curve).
  BeamMap(const mapping::CellMap& map, const BeamMapParams& params = {},
          const mapping::IrResponse* curve = nullptr);

  // Expected range in micrometres of a beam from (x_um, y_um) along
  // `heading` (angle32), or kNoHit when nothing lies within max_range_um
  // (also outside the map's interior).
  int32_t Range(int32_t x_um, int32_t y_um, uint32_t heading) const {
    const int64_t gx = ((static_cast<int64_t>(x_um) - origin_x_um_) * inv_res_q32_ >> 16) - 0x8000;
    const int64_t gy = ((static_cast<int64_t>(y_um) - origin_y_um_) * inv_res_q32_ >> 16) - 0x8000;
    const int64_t ix = gx >> 16, iy = gy >> 16;
    if (ix < 0 || iy < 0 || ix >= width_ - 1 || iy >= height_ - 1) return kNoHit;
    const uint32_t fx = static_cast<uint32_t>(gx & 0xFFFF) >> 1;  // Q15
    const uint32_t fy = static_cast<uint32_t>(gy & 0xFFFF) >> 1;
    const uint32_t k = (heading + dir_round_) >> dir_shift_;
    const uint16_t* p = lut_.data() + static_cast<size_t>(k) * plane_ +
                        static_cast<size_t>(iy) * static_cast<size_t>(width_) +
                        static_cast<size_t>(ix);
    const uint32_t a = (p[0] * (0x8000u - fx) + p[1] * fx) >> 15;
    const uint32_t b = (p[width_] * (0x8000u - fx) + p[width_ + 1] * fx) >> 15;
    const int32_t r = static_cast<int32_t>(((a * (0x8000u - fy) + b * fy) >> 15) << lut_shift_);
    return r >= max_range_um_ ? kNoHit : r;
  }

  // Exact range by grid traversal from any point, up to limit_um; kNoHit
  // if no occupied cell starts within it. The reference for Range().
  int32_t CastExact(int32_t x_um, int32_t y_um, uint32_t heading, int32_t limit_um) const;

  // Is the point free space for the robot's centre?
  bool IsFree(int32_t x_um, int32_t y_um) const {
    const int64_t gx = (static_cast<int64_t>(x_um) - origin_x_um_) * inv_res_q32_ >> 32;
    const int64_t gy = (static_cast<int64_t>(y_um) - origin_y_um_) * inv_res_q32_ >> 32;
    if (gx < 0 || gy < 0 || gx >= width_ || gy >= height_) return false;
    return free_[static_cast<size_t>(gy) * static_cast<size_t>(width_) + static_cast<size_t>(gx)] !=
           0;
  }

  // A pose uniform over free space (uniform cell, position inside it and
  // heading). Requires free_cell_count() > 0.
  Pose SampleFree(Rng* rng) const;
  // The same, as the sampler a ParticleFilter takes.
  Pose Sample(Rng* rng) const { return SampleFree(rng); }
  // A pose from a normal distribution around c (standard deviations sd_xy_um
  // per axis, sd_theta_urad) whose position is free space; after 8 draws
  // in obstacles, one uniform over free space.
  Pose SampleNear(const Pose& c, int32_t sd_xy_um, int64_t sd_theta_urad, Rng* rng) const;
  size_t free_cell_count() const { return free_cells_.size(); }

  int32_t width() const { return width_; }
  int32_t height() const { return height_; }
  int32_t resolution_um() const { return resolution_um_; }
  int32_t origin_x_um() const { return origin_x_um_; }
  int32_t origin_y_um() const { return origin_y_um_; }
  int32_t max_range_um() const { return max_range_um_; }
  int dir_bits() const { return params_.dir_bits; }
  size_t memory_bytes() const { return lut_.size() * sizeof(uint16_t) + free_.size(); }

 private:
  bool Occupied(int64_t ix, int64_t iy) const {
    return ix >= 0 && iy >= 0 && ix < width_ && iy < height_ &&
           occ_[static_cast<size_t>(iy) * static_cast<size_t>(width_) + static_cast<size_t>(ix)];
  }
  // One ray through the grid, cell boundary by cell boundary (a DDA): the
  // cell (x, y) it starts in, the ray lengths tmx, tmy to its first x and y
  // boundaries and tdx, tdy per cell crossed (um, Q30 divided out), the
  // steps sx, sy. Returns the length at which it enters an occupied cell,
  // or -1 once that length would be stop_um or more.
  struct Ray {
    int64_t x, y, tmx, tmy, tdx, tdy;
    int32_t sx, sy;
  };
  int64_t MarchToWall(Ray r, int64_t stop_um) const;
  void BuildTable(const mapping::IrResponse* curve);
  // Single-ray lengths for every heading into planes (units of 2^lut_shift_
  // um, saturated at limit_um).
  void CastPlanes(int64_t limit_um, std::vector<uint16_t>* planes) const;
  void BuildFreeSpace(const mapping::CellMap& map);

  BeamMapParams params_;
  int32_t width_, height_, resolution_um_, origin_x_um_, origin_y_um_;
  int64_t inv_res_q32_;  // round(2^32 / resolution_um)
  int32_t max_range_um_;
  int32_t table_range_um_;            // max range + one cell, so interpolation near the limit holds
  int lut_shift_;                     // table unit = 2^lut_shift um
  int dir_shift_;                     // 32 - dir_bits
  uint32_t dir_round_;                // half a heading step, to round to the nearest
  size_t plane_;                      // cells per heading plane
  std::vector<uint8_t> occ_;          // 1 = obstacle
  std::vector<uint8_t> free_;         // 1 = free space for a particle
  std::vector<uint32_t> free_cells_;  // indices of free_ cells
  std::vector<uint16_t> lut_;         // [heading][iy][ix]
};

}  // namespace khep::localisation
