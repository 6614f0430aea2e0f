// The pick-up state: a pickup_ms pause (robot time) over the food, then the
// site is taken on board.
//
// The site is remembered where the light says the lamp is (the ambient
// tracker's lamp estimate when the pause began; where the robot stands for
// an operator's key press): a new site there, or a known one (the site homed
// on, else the nearest within merge_radius_m) moved toward it by a running
// mean (new weight 0.3; a key press sets it outright).
#pragma once

#include <optional>

#include "khep/task/mission_context.hpp"

namespace khep::task {

class PickUpState {
 public:
  // The pause begins over site (FoodSite::id, 0: unknown or new); key_press:
  // the operator said "food here".
  void Start(const MissionContext& ctx, int site, bool key_press);
  // The pause is over.
  bool Due(const MissionContext& ctx, uint32_t state_ms) const {
    return ctx.Elapsed(state_ms) >= ctx.config.pickup_ms;
  }
  // Takes the site on board: updates it (or adds it), counts the pick-up,
  // reports it in ctx.out.pick_up and resets the ambient flags (the next
  // lamp must be confirmed afresh). Returns its id, or nothing when that
  // site was already on board (e.g. a key press at food already carried).
  std::optional<int> Finish(MissionContext& ctx);

 private:
  int site_ = 0;
  bool key_press_ = false;
  Point2 at_;  // where the food is believed to be
};

}  // namespace khep::task
