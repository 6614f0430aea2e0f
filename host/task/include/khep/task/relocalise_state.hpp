// The relocalise state, entered when EstimateTrust::Lost(): the lost robot
// does not use its pose estimate at all (a place chosen on the map from a
// wrong pose leads anywhere). It finds a wall with the IR and follows it
// (control/wall_follow.hpp): straight on until a front or side sensor sees
// something, then along it at about 2 cm, turning at corners, for up to
// wall_follow.follow_max_m or relocalise_bout_ms; then it turns away from
// that wall (relocalise_turn_rad at relocalise_turn_rad_s) and seeks
// another, up to relocalise_attempts bouts. It ends as soon as the estimate
// has been confident for confident_ms (EstimateTrust::Regained()), and the
// interrupted state resumes with its leg.
#pragma once

#include <cstdint>

#include "khep/control/wall_follow.hpp"
#include "khep/task/estimate_trust.hpp"
#include "khep/task/mission_context.hpp"

namespace khep::task {

class RelocaliseState {
 public:
  struct Step {
    control::Twist twist;
    bool done = false;  // over (regained or given up): resume resume_state()
  };

  explicit RelocaliseState(const MissionConfig& config);

  // Relocalisation interrupts `resume` on the current leg, which is kept
  // for later and cleared now.
  void Start(MissionContext& ctx, State resume);
  // One bout: follow the wall the IR sees now, or seek one straight ahead.
  void StartBout(MissionContext& ctx);
  // One step. When done, the interrupted leg is current again.
  Step Update(MissionContext& ctx, const EstimateTrust& trust);

  State resume_state() const { return resume_; }

 private:
  enum class Phase : uint8_t { kWalls, kTurnAway };

  control::WallFollower wall_;
  Phase phase_ = Phase::kWalls;
  uint32_t phase_start_ms_ = 0;
  int32_t turn_left0_ = 0;  // encoders at the turn's start
  int32_t turn_right0_ = 0;
  int turn_sign_ = 1;  // +1 counter-clockwise
  int attempts_ = 0;   // bouts that ended still lost
  State resume_ = State::kExploreFirst;
  Leg saved_leg_;  // the leg relocalisation interrupted
};

}  // namespace khep::task
