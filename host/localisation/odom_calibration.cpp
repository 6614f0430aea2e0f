#include "khep/localisation/odom_calibration.hpp"

#include <khep/fixed.h>

#include <algorithm>

namespace khep::localisation {

namespace {

constexpr int64_t kA32PerUnit = 2670177;         // angle32 units per 1/256 rad
constexpr int64_t kUmPerUnit = 2000;             // travel unit: 2 mm
constexpr int64_t kA32PerMrad = 683565;          // angle32 units per mrad (truncated)
constexpr int64_t kSumLimit = int64_t{1} << 30;  // halve the sums beyond this

int64_t DivRoundSigned(int64_t a, int64_t b) {  // b > 0
  return a >= 0 ? (a + b / 2) / b : -((-a + b / 2) / b);
}

// num / den as Q16.16, den > 0, |num| < 2^62.
int64_t DivQ16(int64_t num, int64_t den) {
  if (den >= (int64_t{1} << 46)) return num / (den >> 16);
  const int64_t q = num / den, r = num % den;
  return q * 65536 + r * 65536 / den;
}

}  // namespace

OdomCalibration::OdomCalibration(const OdomCalibrationParams& p) : p_(p) {}

int32_t OdomCalibration::Corrected(int32_t dtheta, int64_t ds_um) const {
  if (!p_.enabled) return dtheta;
  const int64_t turned = (static_cast<int64_t>(dtheta) * rot_q16_) >> 16;
  // drift (urad/m) * ds (um) = urad * 1e-6; angle32 = urad * 683.565.
  const int64_t drift = static_cast<int64_t>(drift_urad_per_m_) * ds_um * 683565 / 1000000000;
  return static_cast<int32_t>(turned + drift);
}

int32_t OdomCalibration::DistanceQ16() const {
  if (!p_.enabled || !p_.fit_distance || dist_information_um() < p_.dist_apply_um) return 65536;
  return dist_q16_;
}

int64_t OdomCalibration::dist_information_um() const { return s_o_ * 1000; }

void OdomCalibration::Step(int32_t dtheta, int64_t ds_um) {
  if (!p_.enabled) return;
  if (have_dist_anchor_) {
    // On the heading the fit says the robot had, at the step's middle.
    const int32_t turn = Corrected(dtheta, ds_um);
    const uint32_t mid = heading_ + static_cast<uint32_t>(turn / 2);
    odo_x_um_ += (ds_um * angle32_cos(mid)) >> 30;
    odo_y_um_ += (ds_um * angle32_sin(mid)) >> 30;
    path_um_ += ds_um < 0 ? -ds_um : ds_um;
    heading_ += static_cast<uint32_t>(turn);
    if (path_um_ > p_.max_dist_path_um) have_dist_anchor_ = false;  // too long to say anything
  }
  if (!have_anchor_) return;
  turn_a32_ += dtheta;
  travel_um_ += ds_um;
}

void OdomCalibration::DropAnchor() {
  have_anchor_ = false;
  have_dist_anchor_ = false;
}

void OdomCalibration::Observe(const CalibrationAnchor& est, bool anchor) {
  Observe(est.theta, anchor);
  if (!p_.enabled || !p_.fit_distance) return;
  if (!anchor) {
    pinned_run_ = 0;  // "in a row"
    return;
  }
  FitDistance(est);
}

namespace {

// The variance (um^2) of a position covariance along (ox, oy) (mm, not
// both 0). Covariances are clamped to (100 mm)^2: an anchor is far tighter.
int64_t VarianceAlong(const CalibrationAnchor& a, int64_t ox, int64_t oy) {
  const int64_t lim = int64_t{10000000000};
  const int64_t cxx = std::min(a.cov_xx_um2, lim), cyy = std::min(a.cov_yy_um2, lim);
  const int64_t cxy = std::clamp(a.cov_xy_um2, -lim, lim);
  return (ox * ox * cxx + 2 * ox * oy * cxy + oy * oy * cyy) / (ox * ox + oy * oy);
}

// Whether a mask of pinned directions (CalibrationAnchor::pinned) holds the
// sector of (ox, oy), its opposite, or one either side of them (within
// about 34 deg of the travel's line).
bool PinsAlong(uint16_t pinned, int64_t ox, int64_t oy) {
  while (ox > INT32_MAX || ox < -INT32_MAX || oy > INT32_MAX || oy < -INT32_MAX) {
    ox /= 2;
    oy /= 2;
  }
  const uint32_t a16 = angle16_atan2(static_cast<int32_t>(oy), static_cast<int32_t>(ox));
  const uint32_t sector = ((a16 + 2048u) >> 12) & 15u;
  for (uint32_t k : {15u, 0u, 1u, 7u, 8u, 9u}) {
    if ((pinned >> ((sector + k) & 15u)) & 1u) return true;
  }
  return false;
}

}  // namespace

void OdomCalibration::FitDistance(const CalibrationAnchor& est) {
  const bool had = have_dist_anchor_;
  const int64_t ox = DivRoundSigned(odo_x_um_, 1000), oy = DivRoundSigned(odo_y_um_, 1000);
  const int64_t o2 = ox * ox + oy * oy;  // mm^2
  const int64_t min_mm = p_.min_dist_um / 1000;
  if (!had) {
    if (est.pinned == 0) return;  // nothing in view: no place to measure from
  } else {
    // Not yet, or an anchor that does not pin the travel's direction (the
    // middle of a run along a wall): passed over, the interval goes on. A
    // wall just come into view has not pulled the estimate along yet: the
    // interval ends after dist_pinned_updates pinned anchors in a row.
    if (o2 < min_mm * min_mm) return;
    if (!PinsAlong(est.pinned, ox, oy)) {
      pinned_run_ = 0;
      return;
    }
    if (++pinned_run_ < p_.dist_pinned_updates) return;
  }
  pinned_run_ = 0;
  const CalibrationAnchor from = dist_anchor_;
  have_dist_anchor_ = true;
  dist_anchor_ = est;
  heading_ = est.theta;
  odo_x_um_ = odo_y_um_ = path_um_ = 0;
  if (!had) return;
  // The departure must pin it too, and neither cloud be spread along it.
  const int64_t sd2 = static_cast<int64_t>(p_.anchor_along_sd_um) * p_.anchor_along_sd_um;
  if (!PinsAlong(from.pinned, ox, oy) || VarianceAlong(from, ox, oy) > sd2 ||
      VarianceAlong(est, ox, oy) > sd2)
    return;
  const int64_t ex = DivRoundSigned(int64_t{est.x_um} - from.x_um, 1000);
  const int64_t ey = DivRoundSigned(int64_t{est.y_um} - from.y_um, 1000);
  // The residual under the current fit, along O and across it (mm * |O|),
  // against the gates: across, a heading error between the anchors (the
  // travel is then not known well enough to measure it); along, a jump.
  const int64_t o_mm = static_cast<int64_t>(khep_isqrt64(static_cast<uint64_t>(o2)));
  const int64_t along = ox * ex + oy * ey - ((o2 * dist_q16_) >> 16);
  const int64_t across = ox * ey - oy * ex;
  const int64_t along_gate =
      std::max<int64_t>(p_.dist_outlier_um / 1000, o_mm * p_.dist_outlier_ppm / 1000000);
  const int64_t across_gate = o_mm * p_.dist_across_ppm / 1000000;
  if ((along < 0 ? -along : along) > along_gate * o_mm ||
      (across < 0 ? -across : across) > across_gate * o_mm) {
    dist_rejected_++;
    return;
  }
  s_oo_ += o2;
  s_oe_ += ox * ex + oy * ey;
  s_o_ += o_mm;
  while (s_oo_ > kSumLimit * 1024 || s_oe_ > kSumLimit * 1024 || s_oe_ < -kSumLimit * 1024) {
    s_oo_ /= 2;
    s_oe_ /= 2;
    s_o_ /= 2;
  }
  dist_equations_++;
  const int64_t prior = static_cast<int64_t>(p_.prior_dist_um / 1000) * (p_.prior_dist_um / 1000);
  const int64_t k = DivQ16(s_oe_ + prior, s_oo_ + prior);
  const int64_t lim = static_cast<int64_t>(p_.max_dist_error_ppm) * 65536 / 1000000;
  dist_q16_ = static_cast<int32_t>(std::clamp<int64_t>(k, 65536 - lim, 65536 + lim));
}

void OdomCalibration::Observe(uint32_t theta_est, bool anchor) {
  if (!p_.enabled || !anchor) return;
  const bool had = have_anchor_;
  const int64_t turn = turn_a32_, travel = travel_um_;
  const int64_t turn_mrad = (turn < 0 ? -turn : turn) / kA32PerMrad;
  const int64_t travel_abs = travel < 0 ? -travel : travel;
  if (had && turn_mrad < p_.min_rot_mrad && travel_abs < p_.min_travel_um) return;  // not yet
  const uint32_t from = anchor_theta_;
  have_anchor_ = true;
  anchor_theta_ = theta_est;
  turn_a32_ = 0;
  travel_um_ = 0;
  if (!had || turn_mrad > p_.max_rot_mrad || travel_abs > p_.max_travel_um) return;

  // The fit's prediction, and what the anchors say (modulo a turn: the
  // residual is taken as the wrapped difference).
  const int64_t pred = ((turn * rot_q16_) >> 16) +
                       static_cast<int64_t>(drift_urad_per_m_) * travel / 1000000 * 683565 / 1000;
  const int32_t resid = static_cast<int32_t>(theta_est - from - static_cast<uint32_t>(pred));
  if ((resid < 0 ? -static_cast<int64_t>(resid) : resid) / kA32PerMrad > p_.outlier_mrad) {
    rejected_++;
    return;
  }
  const int64_t r = DivRoundSigned(turn, kA32PerUnit);
  const int64_t d = DivRoundSigned(travel, kUmPerUnit);
  const int64_t y = DivRoundSigned(pred + resid, kA32PerUnit);
  s_rr_ += r * r;
  s_rd_ += r * d;
  s_dd_ += d * d;
  s_ry_ += r * y;
  s_dy_ += d * y;
  auto big = [](int64_t v) { return v > kSumLimit || v < -kSumLimit; };
  while (big(s_rr_) || big(s_rd_) || big(s_dd_) || big(s_ry_) || big(s_dy_)) {
    s_rr_ /= 2;
    s_rd_ /= 2;
    s_dd_ /= 2;
    s_ry_ /= 2;
    s_dy_ /= 2;
  }
  equations_++;
  Solve();
}

void OdomCalibration::Solve() {
  // Prior weights in the equations' units (1/256 rad, 2 mm), squared.
  const int64_t lr = static_cast<int64_t>(p_.prior_rot_mrad) * 256 / 1000;
  const int64_t ld = p_.prior_travel_um / kUmPerUnit;
  const int64_t a00 = s_rr_ + lr * lr, a01 = s_rd_, a11 = s_dd_ + ld * ld;
  const int64_t c0 = s_ry_ + lr * lr, c1 = s_dy_;  // prior k_rot = 1, k_drift = 0
  const int64_t det = a00 * a11 - a01 * a01;
  if (det <= 0) return;
  const int64_t rot = DivQ16(c0 * a11 - a01 * c1, det);
  const int64_t slope = DivQ16(a00 * c1 - a01 * c0, det);  // (1/256 rad) per 2 mm, Q16
  const int64_t rot_lim = static_cast<int64_t>(p_.max_rot_error_ppm) * 65536 / 1000000;
  rot_q16_ = static_cast<int32_t>(std::clamp<int64_t>(rot, 65536 - rot_lim, 65536 + rot_lim));
  // 1/256 rad per 2 mm = 1953125 urad per metre.
  const int64_t drift = slope * 1953125 / 65536;
  drift_urad_per_m_ = static_cast<int32_t>(
      std::clamp<int64_t>(drift, -p_.max_drift_urad_per_m, p_.max_drift_urad_per_m));
}

}  // namespace khep::localisation
