// Differential-drive basics shared by every behaviour in khep::control:
// poses, body twists, wheel commands in robot units, the unit conversions
// and the speed + acceleration limiter that every command passes through
// before it goes on the wire.
//
// Units. Map frame and poses: metres and radians (REP 103: x right, y up,
// theta counter-clockwise from +x). Robot frame: x forward, y left. Wheel
// commands: the firmware's SET_SPEED unit, encoder pulses per 10 ms (one
// unit = mm_per_pulse mm / 10 ms, 0.08 mm / 10 ms = 8 mm/s nominal; hardware
// sheet section 2). Time: robot milliseconds from TELEMETRY timestamps,
// never the wall clock.
//
// Everything here is plain data and pure functions (the limiter keeps only
// its last output), so a replayed log gives the same commands bit for bit.
#pragma once

#include <cstdint>

#include "khep/planning/costmap.hpp"  // planning::Point2
#include "khep/pose.hpp"
#include "khep/robot.h"

namespace khep::control {

using planning::Point2;

// Body velocity: forward speed and turn rate (counter-clockwise positive).
struct Twist {
  double v_m_s = 0;
  double omega_rad_s = 0;
};

// One SET_SPEED command: pulses per 10 ms per wheel (the firmware clamps to
// +-KHEP_SPEED_MAX and ramps by its own accel_max; the limiter below keeps
// well inside both).
struct WheelCommand {
  int16_t left = 0;
  int16_t right = 0;
  friend bool operator==(WheelCommand a, WheelCommand b) {
    return a.left == b.left && a.right == b.right;
  }
  friend bool operator!=(WheelCommand a, WheelCommand b) { return !(a == b); }
};

// Robot geometry used to turn twists into wheel speeds. UNCERTAIN constants
// (hardware sheet sections 1-2): take them from the khepd config, which
// defaults to khep/robot.h.
struct DriveParams {
  double mm_per_pulse = KHEP_PULSE_NM * 1e-6;       // 0.08 mm
  double wheel_base_m = KHEP_WHEEL_BASE_UM * 1e-6;  // 53 mm, centre to centre

  // Metres per second of one speed unit (0.008 for 0.08 mm pulses).
  double unit_m_s() const { return mm_per_pulse * 1e-3 / 0.010; }
};

// Speed units <-> metres per second (unrounded).
double UnitsFromSpeed(double v_m_s, const DriveParams& drive);
double SpeedFromUnits(double units, const DriveParams& drive);

// Twist -> wheel speeds in units (unrounded): v -+ omega * base / 2.
void WheelsFromTwist(const Twist& t, const DriveParams& drive, double* left_units,
                     double* right_units);
// Wheel speeds in units -> twist.
Twist TwistFromWheels(double left_units, double right_units, const DriveParams& drive);

// Signed difference a - b of two cumulative 32-bit encoder counts that may
// have wrapped (modular arithmetic, exact for |a - b| < 2^31).
inline int32_t PulseDelta(int32_t a, int32_t b) {
  return static_cast<int32_t>(static_cast<uint32_t>(a) - static_cast<uint32_t>(b));
}
// Robot time difference t - since, in ms, wrap-safe (u32 firmware clock).
inline uint32_t ElapsedMs(uint32_t t_ms, uint32_t since_ms) { return t_ms - since_ms; }

// Limits every command obeys (on the integer commands actually sent).
struct SpeedLimits {
  int speed_max_units = 30;        // |left|, |right| <= this (30 units = 0.24 m/s)
  double accel_max_units_s = 200;  // per wheel |change| per second (1.6 m/s^2)
  // The dt used by the limiter is clamped to this, so a gap in telemetry
  // cannot release a large step.
  uint32_t max_step_ms = 100;
};

// The last stage before the wire. Given the wanted command and the robot
// time since the previous call, returns the integer command nearest in
// direction to the wanted one such that
//   |left|, |right| <= speed_max_units, and
//   |out - previous out| <= max(1, floor(accel_max_units_s * dt / 1000))
// per wheel, where dt = min(dt_ms, max_step_ms). When the acceleration
// limit binds, both wheels' changes are scaled by the same factor (rounded
// toward zero), so the ratio between them, and with it the curvature, is
// kept as far as integers allow. Deterministic; no allocation.
class SpeedLimiter {
 public:
  explicit SpeedLimiter(const SpeedLimits& limits = {}) : limits_(limits) {}

  WheelCommand Limit(WheelCommand want, uint32_t dt_ms);
  // The largest per-wheel change allowed for a step of dt_ms.
  int MaxStepUnits(uint32_t dt_ms) const;
  // Forget the history (e.g. after a STOP the firmware obeyed at once).
  void Reset(WheelCommand current = {}) { last_ = current; }
  WheelCommand last() const { return last_; }
  const SpeedLimits& limits() const { return limits_; }

 private:
  SpeedLimits limits_;
  WheelCommand last_;
};

// The unrounded command for a twist, rounded to nearest and clamped to
// +-KHEP_SPEED_MAX (the limiter applies the tighter limits).
WheelCommand CommandFromTwist(const Twist& t, const DriveParams& drive);

// Robot-frame coordinates of a map-frame point seen from pose.
Point2 ToRobotFrame(const Pose2& pose, Point2 p);

}  // namespace khep::control
