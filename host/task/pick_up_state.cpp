#include "khep/task/pick_up_state.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace khep::task {

void PickUpState::Start(const MissionContext& ctx, int site, bool key_press) {
  site_ = site;
  key_press_ = key_press;
  // The lamp itself (not where the robot happened to cross the threshold,
  // which depends on the direction it came from); the operator's key
  // press means "here".
  const auto lamp = ctx.ambient.lamp_estimate();
  at_ = !key_press && lamp ? *lamp : ctx.here();
  approaching_ = !key_press && lamp.has_value();
  approach_from_ = ctx.here();
  approach_ms_ = ctx.now_ms;
  confident_start_ = ctx.in.estimate.confident;
}

control::Twist PickUpState::Approach(const MissionContext& ctx) {
  const MissionConfig& config = ctx.config;
  const Point2 here = ctx.here();
  const double d = Distance_m(here, at_);
  if (d <= config.pickup_approach_stop_m ||
      Distance_m(here, approach_from_) >= config.pickup_approach_max_m ||
      ctx.Elapsed(approach_ms_) >= config.pickup_approach_ms) {
    approaching_ = false;
    return {};
  }
  const double rel =
      khep::WrapAngle(std::atan2(at_.y_m - here.y_m, at_.x_m - here.x_m) - ctx.pose.theta_rad);
  // Turn on the spot first when the lamp is well off the nose (it is behind
  // when homing passed its brightest point).
  constexpr double kTurnInPlaceRad = 0.5;
  if (std::fabs(rel) > kTurnInPlaceRad) return {0, std::copysign(1.2, rel)};
  // Slowing down on the last centimetres keeps the stop on the point.
  const double v = std::min(config.pickup_approach_m_s, 2.0 * d);
  return {v * std::cos(rel), 2.5 * rel};
}

std::optional<int> PickUpState::Finish(MissionContext& ctx) {
  FoodSites& sites = ctx.sites;
  FoodSite* site = site_ != 0 ? sites.Find(site_) : nullptr;
  if (site == nullptr) site = sites.Near(at_, ctx.config.merge_radius_m);
  const bool is_new = site == nullptr;
  if (is_new) site = &sites.Add(at_, ctx.now_ms);
  if (site->carried) return std::nullopt;
  if (is_new || key_press_) {
    site->position = at_;
  } else {  // a running mean settles the estimate instead of chasing the last one
    constexpr double kNew = 0.3;
    site->position = {(1 - kNew) * site->position.x_m + kNew * at_.x_m,
                      (1 - kNew) * site->position.y_m + kNew * at_.y_m};
  }
  if (!key_press_ && confident_start_ && ctx.in.estimate.confident) {
    const std::array<double, 9>& cov = ctx.in.estimate.covariance;
    const double sd_m = std::sqrt(std::max(0.0, (cov[0] + cov[4]) / 2));
    FixLandmark(site, ctx.here(), sd_m, ctx.ambient.params());
  }
  site->carried = true;
  site->misses = 0;
  ++site->pickups;
  ++ctx.counters.pickups;
  ctx.out.pick_up = PickUp{ctx.now_ms, site->id, site->position, is_new, key_press_};
  ctx.ambient.ResetFlags();
  return site->id;
}

}  // namespace khep::task
