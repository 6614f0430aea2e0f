// Inverse sensor model of one IR proximity reading for the occupancy grid.
//
// The sensor sees a cone. A reading at distance d marks the cells of the cone
// nearer than d (minus half the hit band) as free, the cells of the band
// around d inside the narrower hit cone as occupied, and says nothing about
// cells beyond: the classic sector model for wide-beam range sensors (Elfes,
// "Using occupancy grids for mobile robot perception and navigation", IEEE
// Computer 22(6), 1989). A reading of "nothing within range" clears the cone
// only up to the range the sensor reliably sees: a dark or oblique surface
// can stay unseen further out, so the far part of the cone is left alone.
// Readings whose distance is beyond max_range_um count as "nothing".
//
// Integer-only and deterministic: positions in micrometres, headings as
// angle32 (2^32 == one turn, CCW), so per-particle maps in SLAM replay
// bit-identically. Each cell of the cone is updated once per reading.
#pragma once

#include <cstdint>

#include "khep/mapping/occupancy_grid.hpp"
#include "khep/pose.hpp"

namespace khep::mapping {

struct IrInverseParams {
  // Largest distance a reading is trusted to report, micrometres. UNCERTAIN:
  // rnr-sdk quotes a useful range of about 8..100 mm; the far end of the
  // response curve is flat, so 60 mm is the default.
  int32_t max_range_um = 60000;
  // "Nothing within range" clears free space up to here. UNCERTAIN.
  int32_t reliable_range_um = 40000;
  // Half-angle of the cone cleared as free, milli-degrees. rnr-sdk models a
  // 30 deg cone; KiKS casts rays over +-60 deg. UNCERTAIN.
  int32_t free_half_angle_mdeg = 12500;
  // Half-angle of the arc marked occupied at the hit, milli-degrees: a wide
  // cone cannot say where on the arc the target is, so only its middle is
  // marked (narrower than the free cone).
  int32_t hit_half_angle_mdeg = 5000;
  // Radial width of the occupied band around d, micrometres; 0 means one
  // cell (the grid resolution).
  int32_t hit_band_um = 0;
};

// Sensor pose in the grid's map frame.
// Fold one reading into the grid. distance_um < 0 means "nothing within
// range". Returns the number of cells updated.
int IntegrateIrReading(OccupancyGrid* grid, const PoseFx& sensor, int32_t distance_um,
                       const IrInverseParams& params);

}  // namespace khep::mapping
