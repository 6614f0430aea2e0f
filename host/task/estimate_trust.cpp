#include "khep/task/estimate_trust.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "khep/task/mission_context.hpp"

namespace khep::task {

bool EstimateTrust::InNest(const MissionConfig& config, const Pose2& pose, double var_xy) {
  const double sd_m = std::sqrt(std::max(0.0, var_xy) / 2);
  return Distance_m(PositionOf(pose), config.nest.centre) + config.dropoff_k_sd * sd_m <=
         config.nest.radius_m;
}

void EstimateTrust::Start(bool confident, uint32_t now_ms) {
  confident_ = confident;
  confidence_since_ms_ = now_ms;
}

void EstimateTrust::Update(const MissionConfig& config, const PoseEstimate& estimate,
                           int32_t left_pulses, int32_t right_pulses, uint32_t now_ms) {
  if (estimate.confident != confident_) {
    confident_ = estimate.confident;
    confidence_since_ms_ = now_ms;
  }
  const auto& c = estimate.covariance;
  const double var_xy = c[0] + c[4];
  const bool known = var_xy > 0 || c[8] > 0;
  tight_ = known && var_xy <= config.tight_sd_xy_m * config.tight_sd_xy_m;
  if (confident_) {
    was_confident_ = true;
    last_confident_ms_ = now_ms;
  }
  // A jump: the estimate moved farther than the wheels did.
  if (have_last_) {
    const double wheels_m = 0.5 *
                            (std::abs(control::PulseDelta(left_pulses, last_left_pulses_)) +
                             std::abs(control::PulseDelta(right_pulses, last_right_pulses_))) *
                            config.drive.mm_per_pulse * 1e-3;
    if (Distance_m(PositionOf(estimate.pose), PositionOf(last_pose_)) > wheels_m + config.jump_m) {
      jumped_ = true;
      last_jump_ms_ = now_ms;
    }
  }
  have_last_ = true;
  last_pose_ = estimate.pose;
  last_left_pulses_ = left_pulses;
  last_right_pulses_ = right_pulses;
  const bool settled =
      !jumped_ || control::ElapsedMs(now_ms, last_jump_ms_) >= config.dropoff_settled_ms;
  const bool recent =
      was_confident_ && control::ElapsedMs(now_ms, last_confident_ms_) <= config.dropoff_recent_ms;
  const bool in_nest =
      (confident_ || (recent && known)) && InNest(config, estimate.pose, known ? var_xy : 0);
  dropoff_sure_ = settled && in_nest;
  dropoff_settling_ = !settled && in_nest;
}

void EstimateTrust::NoteWall(const MissionConfig& config, bool sees_wall, uint32_t now_ms) {
  if (sees_wall) {
    wall_seen_ = true;
    wall_seen_ms_ = now_ms;
  } else if (wall_seen_ && control::ElapsedMs(now_ms, wall_seen_ms_) >= config.wall_seen_hold_ms) {
    wall_seen_ = false;
  }
}

bool EstimateTrust::Lost(const MissionConfig& config, uint32_t now_ms) const {
  const uint32_t patience_ms = tight_       ? config.low_confidence_tight_ms
                               : wall_seen_ ? config.low_confidence_wall_ms
                                            : config.low_confidence_ms;
  return !confident_ && control::ElapsedMs(now_ms, confidence_since_ms_) >= patience_ms;
}

bool EstimateTrust::Regained(const MissionConfig& config, uint32_t now_ms) const {
  return confident_ && control::ElapsedMs(now_ms, confidence_since_ms_) >= config.confident_ms;
}

}  // namespace khep::task
