#include "khep/state/pose_extrapolator.hpp"

#include <cmath>
#include <cstdint>

namespace khep::state {

void PoseExtrapolator::Update(const PoseFx& odom, bool estimate_updated) {
  if (estimate_updated || !anchored_) {
    anchor_ = odom;
    anchored_ = true;
  }
}

Pose2 PoseExtrapolator::PoseNow(const PoseFx& estimate, const PoseFx& odom) const {
  // The odometry increment in the anchor's robot frame ...
  const double dx = (static_cast<int64_t>(odom.x_um) - anchor_.x_um) * 1e-6;
  const double dy = (static_cast<int64_t>(odom.y_um) - anchor_.y_um) * 1e-6;
  const double th0 = RadFromAngle32(anchor_.theta);
  const double lx = std::cos(th0) * dx + std::sin(th0) * dy;
  const double ly = -std::sin(th0) * dx + std::cos(th0) * dy;
  const double dth = RadFromAngle32(odom.theta - anchor_.theta);
  // ... applied in the estimate's.
  const double eth = RadFromAngle32(estimate.theta);
  Pose2 p;
  p.x_m = estimate.x_um * 1e-6 + std::cos(eth) * lx - std::sin(eth) * ly;
  p.y_m = estimate.y_um * 1e-6 + std::sin(eth) * lx + std::cos(eth) * ly;
  p.theta_rad = WrapAngle(eth + dth);
  return p;
}

}  // namespace khep::state
