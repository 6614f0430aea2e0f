// The pick-up state: a short approach onto the lamp, a pickup_ms pause
// (robot time) over the food, then the site is taken on board.
//
// The approach: the light says "at food" (a sensor below pickup_below)
// while the sensor ring is still about 8 cm from the lamp, so the robot's
// centre is about 11 cm from it, outside the 10 cm a pick-up needs (the
// simulator counts one only when the robot rests within a lamp's reach).
// So the robot first drives onto where the light says the lamp is, at up
// to pickup_approach_m_s, until its estimate is within
// pickup_approach_stop_m of that point, it has driven pickup_approach_max_m,
// or pickup_approach_ms has passed; then the pause starts. A key press
// (the operator's "food here") and a pick-up with no light direction pause
// at once.
//
// The site is remembered where the light says the lamp is (the ambient
// tracker's lamp estimate when the pause began; where the robot stands for
// an operator's key press): a new site there, or a known one (the site homed
// on, else the nearest within merge_radius_m) moved toward it by a running
// mean (new weight 0.3; a key press sets it outright). A pick-up from the
// light (not a key press) that began and ended on a confident estimate also
// fixes the site's landmark (FixLandmark) where the robot stands at the
// end: it has driven onto the lamp (the simulator's pick-ups on tuning
// seeds 101-103 of tworooms: 4 to 44 mm from the lamp), where the light's
// own lamp estimate was 56 mm off.
#pragma once

#include <optional>

#include "khep/task/mission_context.hpp"

namespace khep::task {

class PickUpState {
 public:
  // The pause begins over site (FoodSite::id, 0: unknown or new); key_press:
  // the operator said "food here".
  void Start(const MissionContext& ctx, int site, bool key_press);
  // The approach is still on: Approach() gives this step's motion.
  bool approaching() const { return approaching_; }
  // One step of the approach (call while approaching()): the twist toward
  // the lamp, or a stop and approaching() false once it has ended.
  control::Twist Approach(const MissionContext& ctx);
  // Where the food is believed to be (map frame).
  Point2 at() const { return at_; }
  // The pause (which began at state_ms, after the approach) is over.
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
  Point2 at_;                     // where the food is believed to be
  bool approaching_ = false;      // driving onto at_ before the pause
  Point2 approach_from_;          // the estimate where the approach began...
  uint32_t approach_ms_ = 0;      // ...at this robot time
  bool confident_start_ = false;  // the estimate was confident at Start
};

}  // namespace khep::task
