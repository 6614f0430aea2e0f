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
// The distance scale. The heading fit leaves the travel per pulse alone: a
// wheel that rolls 4 % further per pulse than the nominal 0.08 mm (the
// hardware sheet's range is 0.08..0.0833 mm) makes the odometry run short,
// 40 mm per metre, and the cloud slides along a wall (which says nothing
// along it) until a corner pulls it back. Between the same anchors the
// odometry's displacement O (the steps integrated on the anchor's heading
// and the fitted turns) and the estimate's displacement E give one more
// equation, E = k_dist O, taken along O (sum O.E over sum O.O, the same
// fading memory, a prior of one equation of prior_dist_um at k_dist = 1). It
// counts only where the map pins the travel: at both anchors a sensor whose
// ray runs within about 34 deg of O's line sees a wall (the caller's
// CalibrationAnchor::pinned; the middle of a run along a wall pins only the
// side, and the estimate there follows the odometry), at the arrival for
// dist_pinned_updates anchors in a row, and the estimate's
// standard deviation along O is at most anchor_along_sd_um; |O| of at least
// min_dist_um over a path of at most max_dist_path_um; the residual
// E - k_dist O within max(dist_outlier_um, dist_outlier_ppm of |O|) along O
// (a jump) and dist_across_ppm of |O| across it (a heading error between
// the anchors, which would mix the two). The scale is clamped to
// 1 +- max_dist_error_ppm and applied only once the fit rests on
// dist_apply_um of travel (a few per cent is the anchors' own position
// noise over less).
//
// Corrected() applies the fit to one odometry step (DistanceQ16() to its
// travel); the localiser feeds the motion model with odometry re-integrated
// that way.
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
  // The distance scale (see above). UNCERTAIN: the clamp covers the sheet's
  // 0.08..0.0833 mm per pulse (4 %) and a little slip; the gates were set
  // on the tuning seeds (101..110) with the nominal and sloppy robots.
  bool fit_distance = true;
  int32_t anchor_along_sd_um = 10000;
  int32_t min_dist_um = 300000;
  uint32_t dist_pinned_updates = 10;   // the arrival: pinned for this many anchors in a row
  int32_t max_dist_path_um = 3000000;  // a longer path's heading error says more
  int32_t dist_outlier_um = 30000;
  int32_t dist_outlier_ppm = 80000;
  int32_t dist_across_ppm = 50000;  // 3 deg
  int32_t prior_dist_um = 250000;
  int32_t dist_apply_um = 2000000;
  int32_t max_dist_error_ppm = 60000;
};

// An anchor's pose, its position covariance (um^2) and the directions in
// which the map pins it, for the distance fit.
struct CalibrationAnchor {
  int32_t x_um = 0, y_um = 0;
  uint32_t theta = 0;  // angle32
  int64_t cov_xx_um2 = 0, cov_xy_um2 = 0, cov_yy_um2 = 0;
  // Bit k: a sensor whose ray heads (map frame) within sector k of 16
  // (22.5 deg each, sector 0 centred on +x) sees a wall close enough to
  // measure it.
  uint16_t pinned = 0;
};

class OdomCalibration {
 public:
  explicit OdomCalibration(const OdomCalibrationParams& p = {});
  const OdomCalibrationParams& params() const { return p_; }

  // The heading change (angle32, signed) of one odometry step of heading
  // change dtheta and signed travel ds_um, as the fit says the robot turned.
  int32_t Corrected(int32_t dtheta, int64_t ds_um) const;
  // The travel scale to apply to one odometry step, Q16.16 (65536 = as
  // measured, also until the fit rests on dist_apply_um of travel).
  int32_t DistanceQ16() const;
  // Record one odometry step (raw, as measured).
  void Step(int32_t dtheta, int64_t ds_um);
  // The estimate after an update: its heading (angle32) and whether it
  // qualifies as an anchor (the caller checks confidence and spreads).
  // This form fits the heading only.
  void Observe(uint32_t theta_est, bool anchor);
  // The same with the estimate's position and covariance: the distance
  // scale is fitted too.
  void Observe(const CalibrationAnchor& est, bool anchor);
  // Forget the current anchors (the filter lost track or jumped).
  void DropAnchor();

  // The fit: k_rot as Q16.16 (65536 = 1), k_drift in urad per metre.
  int32_t rot_q16() const { return rot_q16_; }
  int32_t drift_urad_per_m() const { return drift_urad_per_m_; }
  uint32_t equations() const { return equations_; }
  // How much turning the fit rests on: the sum of the squared turns of its
  // equations (rad^2, with the same fading memory).
  int64_t turn_information_rad2() const { return s_rr_ / 65536; }
  uint32_t rejected() const { return rejected_; }
  // The distance fit (Q16.16, clamped; applied only by DistanceQ16()), its
  // equations, those rejected by the outlier gate, and the travel it rests
  // on (um, with the fading memory).
  int32_t dist_q16() const { return dist_q16_; }
  uint32_t dist_equations() const { return dist_equations_; }
  uint32_t dist_rejected() const { return dist_rejected_; }
  int64_t dist_information_um() const;

 private:
  void Solve();
  void FitDistance(const CalibrationAnchor& est);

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
  // Distance: the anchor, the odometry's displacement since it (um, on
  // the anchor's heading plus the fitted turns: heading_), and the sums
  // over units of 1 mm: s_oo = sum O.O, s_oe = sum O.E. An interval whose
  // path exceeds max_dist_path_um drops the anchor.
  CalibrationAnchor dist_anchor_;
  bool have_dist_anchor_ = false;
  uint32_t heading_ = 0;
  uint32_t pinned_run_ = 0;  // arrival anchors pinned along O in a row
  int64_t odo_x_um_ = 0, odo_y_um_ = 0, path_um_ = 0;
  int64_t s_oo_ = 0, s_oe_ = 0, s_o_ = 0;  // s_o: sum |O|
  int32_t dist_q16_ = 65536;
  uint32_t dist_equations_ = 0, dist_rejected_ = 0;
};

}  // namespace khep::localisation
