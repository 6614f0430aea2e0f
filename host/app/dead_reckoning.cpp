#include "khep/app/dead_reckoning.hpp"

#include <cstring>

namespace khep::app {

DeadReckoning::DeadReckoning(const ::khep_odom_params& params) : params_(params) {
  std::memset(&odom_, 0, sizeof(odom_));
  khep_odom_init(&odom_, &params_, 0, 0);
}

bool DeadReckoning::Update(int32_t left_pulses, int32_t right_pulses) {
  if (!seeded_) {
    PoseUm keep = pose();
    khep_odom_init(&odom_, &params_, left_pulses, right_pulses);
    if (ever_seeded_) {
      khep_odom_set_pose(&odom_, keep.x_um, keep.y_um, keep.heading);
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

PoseUm DeadReckoning::pose() const {
  PoseUm p;
  angle16_t h = 0;
  khep_odom_pose(&odom_, &p.x_um, &p.y_um, &h);
  p.heading = h;
  return p;
}

}  // namespace khep::app
