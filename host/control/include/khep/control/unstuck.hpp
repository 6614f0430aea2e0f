// Getting unstuck: detect that the robot is not moving although it is told
// to (wheels commanded, encoders still: a stall against an obstacle the IR
// did not see, e.g. a dark or low one), or that it is pressed against
// something ahead (front IR saturated); then back off, turn in place, and
// hand back to the caller, which replans.
//
// Both classes work on robot time and raw encoder counts only (wrap-safe),
// not on the pose estimate, so they still work when localisation is wrong.
#pragma once

#include <cstdint>
#include <deque>

#include "khep/control/avoidance.hpp"
#include "khep/control/drive.hpp"

namespace khep::control {

struct StallParams {
  int min_command_units = 3;  // a wheel is "driven" when |command| >= this
  uint32_t window_ms = 800;   // judged over this much robot time
  // Stalled when a wheel driven (same sign) for the whole window moved less
  // than this fraction of the travel its commands asked for.
  double moved_fraction = 0.25;
  int saturated_raw = 1000;     // front IR (2 or 3) at or above this...
  uint32_t saturated_ms = 500;  // ...for this long: blocked ahead
};

enum class StuckReason { kNone, kStall, kBlockedAhead };
const char* ToString(StuckReason r);

// Two signs of being stuck, either enough:
//   kStall: over the last window_ms every command of one wheel had the same
//     sign and at least min_command_units, but its encoder moved less than
//     moved_fraction of the pulses those commands ask for (one unit = one
//     pulse per 10 ms);
//   kBlockedAhead: IR 2 or 3 at or above saturated_raw for saturated_ms.
// Deterministic: robot time and encoder counts only; no allocation beyond a
// window of samples.
class StallDetector {
 public:
  explicit StallDetector(const StallParams& params = {}) : params_(params) {}

  // One telemetry sample: robot time, the command in effect since the
  // previous sample (the last one sent), cumulative encoder counts and the
  // raw IR. Returns why the robot is stuck, or kNone.
  StuckReason Update(uint32_t t_ms, WheelCommand in_effect, int32_t left_pulses,
                     int32_t right_pulses, const IrReadings& ir);
  // Forget the history (after a manoeuvre, a pause, a new plan).
  void Reset();
  const StallParams& params() const { return params_; }

 private:
  struct Sample {
    uint32_t t_ms;
    WheelCommand cmd;  // in effect from the previous sample up to this one
    int32_t left, right;
  };
  StallParams params_;
  std::deque<Sample> samples_;
  bool saturated_ = false;
  uint32_t saturated_since_ms_ = 0;
};

struct UnstuckParams {
  double backoff_m = 0.03;  // reverse this far (encoder travel)
  double backoff_m_s = 0.05;
  uint32_t backoff_timeout_ms = 1500;
  double turn_rad = 0.8;  // first turn; each repeat adds half of it
  double turn_max_rad = kPi;
  double turn_rad_s = 1.5;
  uint32_t turn_timeout_ms = 3000;
  uint32_t repeat_window_ms = 15000;  // a new start this soon after the last is a repeat
};

enum class UnstuckPhase { kIdle, kBackOff, kTurn, kDone };
const char* ToString(UnstuckPhase p);

// The back-off-and-turn manoeuvre. Start() it, then call Update() every
// sample until phase() is kDone; the caller then replans and Clear()s.
//   kBackOff: reverse at backoff_m_s until the encoders show backoff_m of
//     travel, the rear is blocked, or backoff_timeout_ms passes;
//   kTurn: turn in place toward turn_sign until the encoders show
//     turn_goal_rad() of rotation, or turn_timeout_ms passes;
//   kDone: zero twist until Clear() or the next Start().
// A Start() within repeat_window_ms of the previous one is a repeat: the
// turn grows by half of turn_rad per repeat, up to turn_max_rad.
class Unstuck {
 public:
  Unstuck(const UnstuckParams& params = {}, const DriveParams& drive = {})
      : params_(params), drive_(drive) {}

  // turn_sign: +1 turns left (counter-clockwise), -1 right. Choose it away
  // from the obstacle (e.g. compare the left and right IR signals).
  void Start(uint32_t t_ms, int32_t left_pulses, int32_t right_pulses, int turn_sign);
  // The twist for this sample. rear_blocked (Avoidance) ends the back-off
  // early. Encoder progress decides the phases; each phase has a timeout.
  Twist Update(uint32_t t_ms, int32_t left_pulses, int32_t right_pulses, bool rear_blocked);
  void Clear() { phase_ = UnstuckPhase::kIdle; }

  UnstuckPhase phase() const { return phase_; }
  bool active() const { return phase_ == UnstuckPhase::kBackOff || phase_ == UnstuckPhase::kTurn; }
  int repeats() const { return repeats_; }  // consecutive quick repeats
  double turn_goal_rad() const { return turn_goal_rad_; }

 private:
  UnstuckParams params_;
  DriveParams drive_;
  UnstuckPhase phase_ = UnstuckPhase::kIdle;
  uint32_t phase_start_ms_ = 0;
  int32_t left0_ = 0, right0_ = 0;  // encoders at the phase start
  int turn_sign_ = 1;
  double turn_goal_rad_ = 0;
  bool started_once_ = false;
  uint32_t last_start_ms_ = 0;
  int repeats_ = 0;
};

}  // namespace khep::control
