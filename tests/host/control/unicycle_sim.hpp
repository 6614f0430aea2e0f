// A tiny kinematic simulation for the control and task tests (no khep-sim):
// a differential-drive robot whose wheels follow the commanded speed units
// with a first-order lag, cumulative encoder counts, and IR readings from
// single rays against wall segments through the rnr-sdk white-wall table
// (hardware sheet section 3), each sensor with its own floor.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "khep/control/avoidance.hpp"
#include "khep/control/drive.hpp"

namespace khep::testing {

using control::WheelCommand;
using khep::Pose2;

struct Wall {
  double x0, y0, x1, y1;
};

// Nominal white-wall reading (floor 80 included) at d_mm, linear between the
// table's points; 1023 below 8 mm.
inline double WhiteWall(double d_mm) {
  static const double kD[] = {0, 8, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100};
  static const double kV[] = {1023, 1023, 1000, 450, 275, 190, 150, 125, 110, 100, 90, 80};
  if (d_mm >= 100) return 80;
  for (int i = 1; i < 12; ++i) {
    if (d_mm <= kD[i]) {
      const double t = (d_mm - kD[i - 1]) / (kD[i] - kD[i - 1]);
      return kV[i - 1] + t * (kV[i] - kV[i - 1]);
    }
  }
  return 80;
}

class UnicycleSim {
 public:
  control::DriveParams drive;
  Pose2 pose;
  double tau_s = 0.03;   // wheel speed lag
  bool stalled = false;  // wheels held: no motion, no encoder change
  std::vector<Wall> walls;
  // Per-sensor far-field floor (the white-wall table's floor is 80).
  std::array<double, 8> floor = {40, 150, 60, 110, 20, 180, 90, 70};
  double left_units = 0, right_units = 0;  // actual wheel speeds
  double left_acc = 0, right_acc = 0;      // encoder pulses, fractional
  double min_wall_clearance_m = 1e9;       // body edge to the nearest wall, ever

  int32_t left_pulses() const { return static_cast<int32_t>(std::floor(left_acc)); }
  int32_t right_pulses() const { return static_cast<int32_t>(std::floor(right_acc)); }

  // Advance dt_ms with cmd in effect (1 ms sub-steps).
  void Step(WheelCommand cmd, int dt_ms) {
    for (int k = 0; k < dt_ms; ++k) {
      const double a = 0.001 / (tau_s + 0.001);
      left_units += a * (cmd.left - left_units);
      right_units += a * (cmd.right - right_units);
      if (stalled) continue;
      const double dl = left_units * drive.mm_per_pulse * 1e-3 * 0.1;  // metres in 1 ms
      const double dr = right_units * drive.mm_per_pulse * 1e-3 * 0.1;
      left_acc += left_units * 0.1;
      right_acc += right_units * 0.1;
      const double ds = 0.5 * (dl + dr), dth = (dr - dl) / drive.wheel_base_m;
      const double mid = pose.theta_rad + 0.5 * dth;
      pose.x_m += ds * std::cos(mid);
      pose.y_m += ds * std::sin(mid);
      pose.theta_rad = khep::WrapAngle(pose.theta_rad + dth);
      min_wall_clearance_m = std::min(min_wall_clearance_m, Clearance());
    }
  }

  // Distance from the body edge (radius 35 mm) to the nearest wall.
  double Clearance() const {
    double best = 1e9;
    for (const Wall& w : walls) best = std::min(best, SegmentDistance(w, pose.x_m, pose.y_m));
    return best - 0.035;
  }

  // Raw IR values: one ray per sensor from the Webots poses of hardware
  // sheet section 1 (mm, deg): (15,27) 63, (22,21) 34, (29,7) 0, (29,-7) 0,
  // (22,-21) -36, (15,-27) -68, (-29,-7) 180, (-29,7) 180.
  control::IrReadings Ir() const {
    static const double kPose[8][3] = {{15, 27, 63},   {22, 21, 34},   {29, 7, 0},
                                       {29, -7, 0},    {22, -21, -36}, {15, -27, -68},
                                       {-29, -7, 180}, {-29, 7, 180}};
    control::IrReadings out{};
    const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
    for (int i = 0; i < 8; ++i) {
      const double sx = pose.x_m + (c * kPose[i][0] - s * kPose[i][1]) * 1e-3;
      const double sy = pose.y_m + (s * kPose[i][0] + c * kPose[i][1]) * 1e-3;
      const double a = pose.theta_rad + kPose[i][2] * khep::kPi / 180;
      const double d = Ray(sx, sy, std::cos(a), std::sin(a));
      const double v = WhiteWall(d * 1e3) - 80 + floor[i];
      out[i] = static_cast<uint16_t>(std::clamp(v, 0.0, 1023.0));
    }
    return out;
  }

 private:
  static double SegmentDistance(const Wall& w, double px, double py) {
    const double ex = w.x1 - w.x0, ey = w.y1 - w.y0;
    const double t =
        std::clamp(((px - w.x0) * ex + (py - w.y0) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
    return std::hypot(w.x0 + t * ex - px, w.y0 + t * ey - py);
  }
  double Ray(double ox, double oy, double dx, double dy) const {
    double best = 1.0;
    for (const Wall& w : walls) {
      const double ex = w.x1 - w.x0, ey = w.y1 - w.y0;
      const double den = dx * ey - dy * ex;
      if (std::fabs(den) < 1e-12) continue;
      const double t = ((w.x0 - ox) * ey - (w.y0 - oy) * ex) / den;
      const double u = ((w.x0 - ox) * dy - (w.y0 - oy) * dx) / den;
      if (t >= 0 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    return best;
  }
};

}  // namespace khep::testing
