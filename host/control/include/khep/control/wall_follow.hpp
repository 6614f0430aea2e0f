// Finding and following a wall from the IR alone, for a robot whose pose
// estimate cannot be trusted (localisation lost or not confident).
//
// A route to "the nearest wall" chosen on the map from a wrong pose leads
// anywhere; the IR does not depend on the estimate. The IR model is only
// informative within its ~6 cm reach, so the lost robot should be beside a
// wall, moving along it and turning at its corners: that is the evidence a
// localiser needs to tell places apart. WallFollower does this:
//
//   kSeek:   drive straight at seek_m_s until one of the six front and side
//            sensors (0..5) reads at least seen_signal; the side with the
//            larger sum of signals (0+1+2 against 3+4+5) becomes the
//            followed side. Reactive avoidance (Avoidance) stays on top of
//            this, as in every driving state, so an obstacle met at an
//            angle is turned away from, not hit.
//   kFollow: keep the followed side's nearness m = side + diagonal signal
//            (sensor 0 + 1 on the left, 5 + 4 on the right) at target_signal:
//            omega = -side * gain * ln(m / target_signal), clamped, so the
//            law works on the ratio of signals and a sensor with 15 % more
//            gain only moves the robot a millimetre or two. The diagonal
//            looks ahead: a wall turning toward the robot raises it before
//            the side sensor.
//            Too near (turning away at omega_max_rad_s): in place.
//            Inner corner: a front sensor (2 or 3) at or above
//            corner_signal (or at seen_signal with nothing beside: a wall
//            met head-on), or the side's diagonal at diagonal_corner_signal
//            (a corner met at an angle), turns the robot in place away from
//            the wall until both front sensors are below corner_clear_signal
//            and the diagonal below diagonal_clear_signal: whatever is ahead
//            of abeam must be seen, not left to the blind flank (no sensor
//            between -68 and 180 degrees).
//            Outer corner or a gap: m below lost_signal drives on for
//            lost_straight_m (the body clears the wall's end), then turns
//            in place toward the side and drives on (a thin wall's end
//            needs two such turns); a wall not found again after
//            lost_max_turns turns ends the follow (kSeek). No arcs: the
//            flank behind the side sensor is blind, and an arc round a
//            corner swings it into the corner.
//   The follow is bounded: after follow_max_m along walls the follower
//   reports done() (the caller decides what next: it is still lost after
//   that much evidence, e.g. turn away and seek another wall).
//
// Distances are encoder travel (forward, the mean of both wheels), not
// pose estimates. Robot time only; deterministic; no allocation.
//
// Sensor order and signal scale: avoidance.hpp (signals above each
// sensor's tracked floor; white wall nominal 370 at 20 mm, 195 at 30 mm,
// 110 at 40 mm, 70 at 50 mm).
#pragma once

#include <cstdint>

#include "khep/control/avoidance.hpp"
#include "khep/control/drive.hpp"

namespace khep::control {

struct WallFollowParams {
  double seek_m_s = 0.08;
  double follow_m_s = 0.06;
  int seen_signal = 80;  // a wall within about 5 cm of a front or side sensor
  // Side + diagonal signal kept along the wall: about 25 mm between the
  // side sensor and the wall (body about 20 mm off it with nominal gains;
  // khep-sim's cone on a low-gain sensor: 10 mm), inside the reach where the
  // IR model tells distances apart, outside avoidance's side band. 150
  // (10 mm farther out) cost the localiser its evidence: iar2016 10 x 10
  // min, ATE 90.6 -> 284.6 mm, drop-offs 76 -> 47.
  int target_signal = 260;
  double gain_rad_s = 1.6;  // turn rate per unit of ln(m / target)
  double omega_max_rad_s = 1.5;
  int corner_signal = 140;  // front (2, 3) this high: inner corner, turn in place
  int corner_clear_signal = 70;
  // The followed side's diagonal (1 or 4) this high: a corner met at an
  // angle, turn in place as for an inner corner until below the clear value.
  int diagonal_corner_signal = 300;
  int diagonal_clear_signal = 150;
  double corner_turn_rad_s = 1.5;
  int lost_signal = 40;  // side + diagonal below this: the wall has ended
  // Then: straight on lost_straight_m (the flank clears the corner by about
  // that much less the body radius), turn in place by lost_turn_rad toward
  // the side, straight on lost_after_turn_m, turn again, ...; after
  // lost_max_turns turns without the wall, seek another.
  double lost_straight_m = 0.06;
  double lost_turn_rad = 1.5708;
  double lost_after_turn_m = 0.10;
  int lost_max_turns = 3;
  double follow_max_m = 2.0;  // bounded follow: done() after this much
};

enum class WallPhase : uint8_t { kSeek, kFollow, kCorner, kLost };
const char* ToString(WallPhase p);

class WallFollower {
 public:
  explicit WallFollower(const WallFollowParams& params = {}, const DriveParams& drive = {})
      : params_(params), drive_(drive) {}

  // Start seeking (side 0) or following a known side (+1 left, -1 right)
  // from the current encoder counts.
  void Start(int32_t left_pulses, int32_t right_pulses, int side = 0);
  // The twist for this sample from the IR signals (IrBaseline::Signals) and
  // the cumulative encoder counts.
  Twist Update(const IrSignals& s, int32_t left_pulses, int32_t right_pulses);

  WallPhase phase() const { return phase_; }
  int side() const { return side_; }                 // 0 while seeking
  double followed_m() const { return followed_m_; }  // travel along walls
  double seek_m() const { return seek_m_; }          // travel while seeking
  bool done() const { return followed_m_ >= params_.follow_max_m; }
  const WallFollowParams& params() const { return params_; }
  // The side that sees more (+1 left, -1 right) among sensors 0..5, ties left.
  static int NearerSide(const IrSignals& s);
  // True when a front or side sensor (0..5) reads at least signal.
  static bool SeesWall(const IrSignals& s, int signal);

 private:
  double Travel(int32_t left_pulses, int32_t right_pulses);

  WallFollowParams params_;
  DriveParams drive_;
  WallPhase phase_ = WallPhase::kSeek;
  int side_ = 0;
  int32_t left_ = 0, right_ = 0;  // encoders at the previous update
  double followed_m_ = 0, seek_m_ = 0, lost_m_ = 0;
  int lost_stage_ = 0;  // 0 straight, 1 turning, 2 straight after a turn
  int lost_turns_ = 0;
  bool was_lost_ = false;                     // a corner manoeuvre ran since Start()...
  double since_lost_m_ = 0;                   // ...and this much wall has been followed since
  int32_t turn_left0_ = 0, turn_right0_ = 0;  // encoders at the turn's start
};

}  // namespace khep::control
