// The mapper: folds a robot pose and its IR readings into an occupancy grid.
// Each update clears the robot's footprint (the body stands on free space)
// and then integrates every trusted sensor's reading through the IR inverse
// model (ir_inverse_model.hpp), so a hit wins where the two overlap. The
// readings are integrated again only after the robot has moved min_move_m
// or turned min_turn_rad since the last update: a robot standing still
// would otherwise drive every cell it sees to the clamp on one repeated
// reading.
//
// The caller picks the pose (an estimate, dead reckoning or a true pose)
// and whether to map at all; the mapper does not know where it came from.
// The readings must be referred to the response curve's floor (each
// sensor's own floor removed, the curve's put back), since the per-sensor
// floors differ by more than the curve's far range.
//
// Deterministic: the same poses and readings give the same grid.
#pragma once

#include <cstdint>
#include <vector>

#include "khep/mapping/ir_inverse_model.hpp"
#include "khep/mapping/ir_response.hpp"
#include "khep/mapping/occupancy_grid.hpp"
#include "khep/pose.hpp"

namespace khep::mapping {

struct MapperParams {
  double min_move_m = 0.005;                // integrate again after this much driving
  double min_turn_rad = 5.0 * kPi / 180.0;  // ... or this much turning
  // Radius of the disc cleared under the robot: a little inside the 35 mm
  // body radius, so a wall the robot touches is not cleared.
  double footprint_m = 0.030;
  IrInverseParams ir;
};

class Mapper {
 public:
  // resolution_um: the grid's cell size. ir_mounts: each sensor's pose in
  // the robot frame (um, angle32), in read-out order; sensors beyond
  // kIrCount are ignored. curve: raw value -> distance.
  Mapper(int32_t resolution_um, std::vector<PoseFx> ir_mounts, IrResponse curve = IrResponse(),
         const MapperParams& params = {});

  // One step at pose (map frame). ir_ref: kIrCount readings on the curve's
  // floor; sensors whose bit is set in ignored_mask map nothing. Returns
  // true when the grid was updated, false when the robot has not moved
  // enough since the last update.
  bool Update(const Pose2& pose, const uint16_t* ir_ref, uint8_t ignored_mask);

  const OccupancyGrid& grid() const { return grid_; }
  uint64_t updates() const { return updates_; }
  const IrResponse& curve() const { return curve_; }
  const MapperParams& params() const { return params_; }

 private:
  void ClearFootprint(const Pose2& pose);

  OccupancyGrid grid_;
  std::vector<PoseFx> mounts_;
  IrResponse curve_;
  MapperParams params_;
  int32_t raw_at_max_range_;  // readings below this are "nothing within range"
  bool mapped_once_ = false;
  Pose2 last_;
  uint64_t updates_ = 0;
};

}  // namespace khep::mapping
