#include "khep/state/dead_reckoning.hpp"

#include <cstring>

namespace khep::state {

DeadReckoning::DeadReckoning(const ::khep_odom_params& params) : params_(params) {
  std::memset(&odom_, 0, sizeof(odom_));
  khep_odom_init(&odom_, &params_, 0, 0);
}

bool DeadReckoning::Update(int32_t left_pulses, int32_t right_pulses) {
  if (!seeded_) {
    const PoseFx keep = pose();
    khep_odom_init(&odom_, &params_, left_pulses, right_pulses);
    if (ever_seeded_) {
      khep_odom_set_pose(&odom_, keep.x_um, keep.y_um, static_cast<angle16_t>(keep.theta >> 16));
    }
    seeded_ = true;
    ever_seeded_ = true;
    return true;
  }
  if (khep_odom_update(&odom_, left_pulses, right_pulses) != 0) {
    jumps_++;
    return false;
  }
  return true;
}

PoseFx DeadReckoning::pose() const {
  PoseFx p;
  angle16_t h = 0;
  khep_odom_pose(&odom_, &p.x_um, &p.y_um, &h);
  p.theta = static_cast<angle32_t>(h) << 16;
  return p;
}

}  // namespace khep::state
