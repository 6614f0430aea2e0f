#include "khep/task/pick_up_state.hpp"

namespace khep::task {

void PickUpState::Start(const MissionContext& ctx, int site, bool key_press) {
  site_ = site;
  key_press_ = key_press;
  // The lamp itself (not where the robot happened to cross the threshold,
  // which depends on the direction it came from); the operator's key
  // press means "here".
  const auto lamp = ctx.ambient.lamp_estimate();
  at_ = !key_press && lamp ? *lamp : ctx.here();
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
  site->carried = true;
  site->misses = 0;
  ++site->pickups;
  ++ctx.counters.pickups;
  ctx.out.pick_up = PickUp{ctx.now_ms, site->id, site->position, is_new, key_press_};
  ctx.ambient.ResetFlags();
  return site->id;
}

}  // namespace khep::task
