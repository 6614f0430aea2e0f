// The homing state: steer onto a lamp that has been seen, until it is close
// enough to pick up.
//
// Phototaxis goes straight for the light (its map-frame heading from the
// ambient tracker); when the map puts a wall between the robot and where the
// lamp seems to be, a route there is followed instead (replanned when the
// lamp estimate moves more than 5 cm, at most once per kRetryMs). The food
// is picked up when the ambient tracker says at_food(), or when the light,
// after getting close (below pickup_below + 40), has clearly faded for three
// samples at more than 3 cm from its brightest point: the lamp is behind (a
// dim lamp may never read below pickup_below). Homing gives up, and ignores
// the light there for ignore_ms, after homing_timeout_ms, when the light has
// been gone for 2 s, or when a new lamp turns out to be a site already on
// board.
#pragma once

#include <cstdint>

#include "khep/task/mission_context.hpp"

namespace khep::task {

class HomingState {
 public:
  enum class Verdict : uint8_t {
    kSteer,   // keep homing with the twist given
    kPickUp,  // the lamp is here: pick up site()
    kGiveUp,  // not food after all, or lost: back to the interrupted task
  };
  struct Step {
    control::Twist twist;
    Verdict verdict = Verdict::kSteer;
  };

  // Homing on site (FoodSite::id), or 0 for a new lamp, from the light
  // seen now.
  void Start(MissionContext& ctx, int site);
  // Homing again after an interruption: the light counts as seen now.
  void Resume(uint32_t now_ms) { light_seen_ms_ = now_ms; }
  // One step; state_ms is the robot time homing was (re)entered.
  Step Update(MissionContext& ctx, uint32_t state_ms);

  int site() const { return site_; }

 private:
  int site_ = 0;                // 0: a new lamp
  uint16_t best_light_ = 1023;  // brightest reading since the start...
  Point2 best_light_at_;        // ...and where the robot was then
  uint32_t light_seen_ms_ = 0;  // robot time the light was last above detect level
  int rising_ = 0;              // consecutive samples clearly darker than the best
  Point2 goal_;                 // the lamp estimate the route leads to
  uint32_t plan_ms_ = 0;        // robot time of that route
};

}  // namespace khep::task
