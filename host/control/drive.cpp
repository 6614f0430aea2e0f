#include "khep/control/drive.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace khep::control {

double UnitsFromSpeed(double v_m_s, const DriveParams& drive) { return v_m_s / drive.unit_m_s(); }

double SpeedFromUnits(double units, const DriveParams& drive) { return units * drive.unit_m_s(); }

void WheelsFromTwist(const Twist& t, const DriveParams& drive, double* left_units,
                     double* right_units) {
  const double half = 0.5 * t.omega_rad_s * drive.wheel_base_m;
  *left_units = UnitsFromSpeed(t.v_m_s - half, drive);
  *right_units = UnitsFromSpeed(t.v_m_s + half, drive);
}

Twist TwistFromWheels(double left_units, double right_units, const DriveParams& drive) {
  const double l = SpeedFromUnits(left_units, drive);
  const double r = SpeedFromUnits(right_units, drive);
  return {0.5 * (l + r), (r - l) / drive.wheel_base_m};
}

namespace {

int16_t ClampUnits(double u, int max_units) {
  const double r = std::nearbyint(u);
  return static_cast<int16_t>(
      std::clamp(r, -static_cast<double>(max_units), static_cast<double>(max_units)));
}

}  // namespace

WheelCommand CommandFromTwist(const Twist& t, const DriveParams& drive) {
  double l = 0, r = 0;
  WheelsFromTwist(t, drive, &l, &r);
  return {ClampUnits(l, KHEP_SPEED_MAX), ClampUnits(r, KHEP_SPEED_MAX)};
}

int SpeedLimiter::MaxStepUnits(uint32_t dt_ms) const {
  const uint32_t dt = std::min(dt_ms, limits_.max_step_ms);
  const int step = static_cast<int>(std::floor(limits_.accel_max_units_s * dt / 1000.0));
  return std::max(step, 1);
}

WheelCommand SpeedLimiter::Limit(WheelCommand want, uint32_t dt_ms) {
  const int vmax = std::max(limits_.speed_max_units, 0);
  int l = std::clamp<int>(want.left, -vmax, vmax);
  int r = std::clamp<int>(want.right, -vmax, vmax);
  // Clamping each wheel alone would change the curvature: scale both.
  const int big = std::max(std::abs(want.left), std::abs(want.right));
  if (big > vmax) {
    l = want.left * vmax / big;
    r = want.right * vmax / big;
  }
  const int dl = l - last_.left, dr = r - last_.right;
  const int step = MaxStepUnits(dt_ms);
  const int dmax = std::max(std::abs(dl), std::abs(dr));
  if (dmax > step) {
    // Integer division truncates toward zero: never beyond the step.
    l = last_.left + dl * step / dmax;
    r = last_.right + dr * step / dmax;
  }
  last_ = {static_cast<int16_t>(l), static_cast<int16_t>(r)};
  return last_;
}

Point2 ToRobotFrame(const Pose2& pose, Point2 p) {
  const double dx = p.x_m - pose.x_m, dy = p.y_m - pose.y_m;
  const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
  return {c * dx + s * dy, -s * dx + c * dy};
}

}  // namespace khep::control
