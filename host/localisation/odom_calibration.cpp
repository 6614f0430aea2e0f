#include "khep/localisation/odom_calibration.hpp"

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

void OdomCalibration::Step(int32_t dtheta, int64_t ds_um) {
  if (!p_.enabled || !have_anchor_) return;
  turn_a32_ += dtheta;
  travel_um_ += ds_um;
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
