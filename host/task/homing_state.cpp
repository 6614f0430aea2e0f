#include "khep/task/homing_state.hpp"

#include <algorithm>
#include <cmath>

namespace khep::task {
namespace {

constexpr uint32_t kLightLostMs = 2000;  // homing gives up when the light is gone this long

}  // namespace

void HomingState::Start(MissionContext& ctx, int site) {
  site_ = site;
  best_light_ = ctx.ambient.min_value();
  best_light_at_ = ctx.here();
  light_seen_ms_ = ctx.now_ms;
  rising_ = 0;
  ctx.follower.Clear();
}

HomingState::Step HomingState::Update(MissionContext& ctx, uint32_t state_ms) {
  const MissionConfig& config = ctx.config;
  const FoodSensing& fs = config.food_sensing;
  if (ctx.in.has_ambient) {
    const uint16_t v = ctx.ambient.min_value();
    if (v < best_light_) {
      best_light_ = v;
      best_light_at_ = ctx.here();
    }
    if (v < fs.detect_below) light_seen_ms_ = ctx.now_ms;
    if (ctx.ambient.at_food()) return {{}, Verdict::kPickUp};
    // A new lamp that turns out to be a site already carried: not food.
    if (site_ == 0) {
      const Point2 here = ctx.here();
      const auto lamp = ctx.ambient.lamp_estimate();
      for (const FoodSite& site : ctx.sites.all()) {
        const double d = Distance_m(site.position, here);
        const bool shining = lamp && Distance_m(site.position, *lamp) < config.merge_radius_m &&
                             d < config.known_light_radius_m;
        if (site.carried && (d < config.merge_radius_m || shining)) {
          ctx.ignore.push_back({here, ctx.now_ms + config.ignore_ms});
          return {{}, Verdict::kGiveUp};
        }
      }
    }
    // Clearly past the brightest point, after getting close: the lamp is
    // behind; take it there (a dim lamp may never read below pickup_below).
    const int margin = std::max(15, best_light_ / 5);
    rising_ = v > best_light_ + margin && !ctx.follower.has_path() ? rising_ + 1 : 0;
    if (best_light_ < fs.pickup_below + 40 && rising_ >= 3 &&
        Distance_m(best_light_at_, ctx.here()) > 0.03) {
      return {{}, Verdict::kPickUp};
    }
  }
  if (ctx.Elapsed(state_ms) >= config.homing_timeout_ms ||
      ctx.Elapsed(light_seen_ms_) >= kLightLostMs) {
    ctx.ignore.push_back({best_light_at_, ctx.now_ms + config.ignore_ms});
    return {{}, Verdict::kGiveUp};
  }
  // Phototaxis goes straight for the light; when a wall stands between the
  // robot and where the lamp seems to be, follow a route there instead.
  const control::Twist current = ctx.CommandedTwist();
  const auto lamp = ctx.ambient.lamp_estimate();
  if (lamp && !ctx.planner.Clear(ctx.here(), *lamp)) {
    const bool stale = !ctx.follower.has_path() ||
                       (Distance_m(*lamp, goal_) > 0.05 && ctx.Elapsed(plan_ms_) >= kRetryMs);
    if (stale) {
      if (const auto route = ctx.planner.Plan(ctx.here(), *lamp)) {
        ctx.follower.SetPath(route->points);
        ++ctx.path_version;
        ctx.CountReplan(ReplanReason::kNewLeg);
        goal_ = *lamp;
        plan_ms_ = ctx.now_ms;
      }
    }
    if (ctx.follower.has_path() && !ctx.follower.arrived()) {
      const control::FollowOutput f = ctx.follower.Update(ctx.pose, current);
      ctx.out.follow = f.mode;
      return {f.twist, Verdict::kSteer};
    }
  } else if (ctx.follower.has_path()) {
    ctx.follower.Clear();
  }
  const auto heading = ctx.ambient.light_heading_rad();
  if (!heading) return {{0.02, 0}, Verdict::kSteer};
  const double rel = khep::WrapAngle(*heading - ctx.pose.theta_rad);
  constexpr double kTurnInPlaceRad = 0.6;
  if (std::fabs(rel) > kTurnInPlaceRad) return {{0, std::copysign(1.2, rel)}, Verdict::kSteer};
  return {{config.homing_m_s * (1 - 0.5 * std::fabs(rel) / kTurnInPlaceRad), 2.0 * rel},
          Verdict::kSteer};
}

}  // namespace khep::task
