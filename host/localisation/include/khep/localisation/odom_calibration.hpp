// Online calibration of the odometry's heading, from the localiser's own
// confident headings (integer-only, like the rest of the filter core).
//
// Why: a differential drive whose true wheel base or per-wheel scales are a
// little off the nominal constants turns its odometry heading wrong in a
// systematic way, which a random-walk motion model only covers by growing
// the cloud. With B the nominal and B' the true wheel base and e_l, e_r the
// wheels' scale errors, one odometry step of heading change dth and travel
// ds truly turns the robot by
//   dth' = k_rot dth + k_drift ds,
//   k_rot = (B / B') (1 + (e_l + e_r) / 2),   k_drift = (e_r - e_l) / B'
// (first order in the errors). khep-sim draws B' with sigma 2 % and the
// scales with sigma 1 % (tools/sim/README.md; the hardware sheet gives
// 50 to 56 mm against 53 mm nominal): k_rot is off by a few per cent (a
// spin on the spot gains or loses several degrees per turn) and k_drift
// reaches 0.4 rad/m (24 deg per metre across open floor: 0.6 m from a wall
// the heading is 14 deg off and the robot 70 mm to the side).
//
// How: between two moments at which the estimate is confident with a tight
// heading (anchors), the estimated heading change is one linear equation
// in the two unknowns: dtheta_est = k_rot R + k_drift D, with R the summed
// odometry heading change and D the summed signed travel since the first
// anchor. Least squares over the equations (normal equations, halved when
// they grow: a fading memory), with a prior of k_rot = 1, k_drift = 0 worth
// one equation of prior_rot_mrad of turning and prior_travel_um of travel.
// An equation whose residual under the current fit exceeds outlier_mrad is
// dropped (a wrong cluster, a jump). The fit is clamped to the ranges below.
//
// Corrected() applies the fit to one odometry step; the localiser feeds the
// motion model with odometry re-integrated that way.
#pragma once

#include <cstdint>

namespace khep::localisation {

struct OdomCalibrationParams {
  bool enabled = true;
  // An anchor: confident, and the estimate's heading standard deviation and
  // position standard deviation sqrt(var x + var y) at most these.
  int64_t anchor_sd_theta_urad = 52360;  // 3 deg
  int32_t anchor_sd_xy_um = 20000;
  // An equation needs this much turning or travel since the last anchor
  // (less says nothing above the anchors' own heading noise of a degree or
  // two); beyond max_* the interval is dropped (the heading difference of
  // the anchors is only known modulo a turn).
  int32_t min_rot_mrad = 1500;
  int32_t min_travel_um = 250000;
  int32_t max_rot_mrad = 30000;
  int32_t max_travel_um = 8000000;
  int32_t outlier_mrad = 350;        // 20 deg
  int32_t prior_rot_mrad = 1000;     // the prior: one equation of 1 rad...
  int32_t prior_travel_um = 250000;  // ...and of 0.25 m
  // Clamps (UNCERTAIN, from the hardware sheet's wheel-base range 50..56 mm
  // around 53 and scale errors of a few per cent): k_rot within 1 +- 8 %,
  // |k_drift| <= 0.6 rad/m.
  int32_t max_rot_error_ppm = 80000;
  int32_t max_drift_urad_per_m = 600000;
};

class OdomCalibration {
 public:
  explicit OdomCalibration(const OdomCalibrationParams& p = {});
  const OdomCalibrationParams& params() const { return p_; }

  // The heading change (angle32, signed) of one odometry step of heading
  // change dtheta and signed travel ds_um, as the fit says the robot turned.
  int32_t Corrected(int32_t dtheta, int64_t ds_um) const;
  // Record one odometry step (raw, as measured).
  void Step(int32_t dtheta, int64_t ds_um);
  // The estimate after an update: its heading (angle32) and whether it
  // qualifies as an anchor (the caller checks confidence and spreads).
  void Observe(uint32_t theta_est, bool anchor);
  // Forget the current anchor (the filter lost track or jumped).
  void DropAnchor() { have_anchor_ = false; }

  // The fit: k_rot as Q16.16 (65536 = 1), k_drift in urad per metre.
  int32_t rot_q16() const { return rot_q16_; }
  int32_t drift_urad_per_m() const { return drift_urad_per_m_; }
  uint32_t equations() const { return equations_; }
  // How much turning the fit rests on: the sum of the squared turns of its
  // equations (rad^2, with the same fading memory).
  int64_t turn_information_rad2() const { return s_rr_ / 65536; }
  uint32_t rejected() const { return rejected_; }

 private:
  void Solve();

  OdomCalibrationParams p_;
  // Fit, and the normal equations over units of 1/256 rad (turn r, heading
  // change y) and 2 mm (travel d): s_rr = sum r^2, s_rd, s_dd, s_ry, s_dy.
  int32_t rot_q16_ = 65536;
  int32_t drift_urad_per_m_ = 0;
  int64_t s_rr_ = 0, s_rd_ = 0, s_dd_ = 0, s_ry_ = 0, s_dy_ = 0;
  bool have_anchor_ = false;
  uint32_t anchor_theta_ = 0;
  int64_t turn_a32_ = 0;   // since the anchor: summed raw heading change (angle32 units)
  int64_t travel_um_ = 0;  // and signed travel
  uint32_t equations_ = 0, rejected_ = 0;
};

}  // namespace khep::localisation
