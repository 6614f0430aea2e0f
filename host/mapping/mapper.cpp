#include "khep/mapping/mapper.hpp"

#include <cmath>
#include <utility>

namespace khep::mapping {

Mapper::Mapper(int32_t resolution_um, std::vector<PoseFx> ir_mounts, IrResponse curve,
               const MapperParams& params)
    : grid_(resolution_um),
      mounts_(std::move(ir_mounts)),
      curve_(std::move(curve)),
      params_(params),
      raw_at_max_range_(curve_.RawAt(params_.ir.max_range_um)) {}

void Mapper::ClearFootprint(const Pose2& pose) {
  const int32_t r_cells = static_cast<int32_t>(params_.footprint_m * 1e6 / grid_.resolution_um());
  const CellIndex c0 = grid_.CellAt(UmFromM(pose.x_m), UmFromM(pose.y_m));
  for (int32_t dy = -r_cells; dy <= r_cells; dy++) {
    for (int32_t dx = -r_cells; dx <= r_cells; dx++) {
      if (dx * dx + dy * dy > r_cells * r_cells) continue;
      grid_.ApplyMiss({c0.x + dx, c0.y + dy});
    }
  }
}

bool Mapper::Update(const Pose2& pose, const uint16_t* ir_ref, uint8_t ignored_mask) {
  if (mapped_once_ && std::hypot(pose.x_m - last_.x_m, pose.y_m - last_.y_m) < params_.min_move_m &&
      std::fabs(WrapAngle(pose.theta_rad - last_.theta_rad)) < params_.min_turn_rad) {
    return false;
  }
  mapped_once_ = true;
  last_ = pose;
  updates_++;

  ClearFootprint(pose);
  const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
  const uint32_t th_a32 = Angle32FromRad(pose.theta_rad);
  for (size_t k = 0; k < mounts_.size() && k < static_cast<size_t>(kIrCount); k++) {
    if ((ignored_mask >> k) & 1u) continue;
    const double mx = mounts_[k].x_um * 1e-6, my = mounts_[k].y_um * 1e-6;
    PoseFx sp;
    sp.x_um = UmFromM(pose.x_m + c * mx - s * my);
    sp.y_um = UmFromM(pose.y_m + s * mx + c * my);
    sp.theta = th_a32 + mounts_[k].theta;
    const int32_t raw = ir_ref[k];
    const int32_t d_um = raw >= raw_at_max_range_ ? curve_.DistanceAt(raw) : -1;
    IntegrateIrReading(&grid_, sp, d_um, params_.ir);
  }
  return true;
}

}  // namespace khep::mapping
