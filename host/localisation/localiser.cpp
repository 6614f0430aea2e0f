#include "khep/localisation/localiser.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "khep/localisation/fx_math.hpp"

namespace khep::localisation {

namespace {
BeamMapParams WithRange(BeamMapParams b, int32_t range_um) {
  b.max_range_um = std::max(b.max_range_um, range_um);
  return b;
}
int32_t AbsA32(int32_t a) { return a == INT32_MIN ? INT32_MAX : (a < 0 ? -a : a); }
}  // namespace

template <class Draw>
Pose ScanGuidedSampler::Pick(Draw draw, Rng* rng) const {
  if (tries_ == 1) return draw();
  Pose cand[64];
  q16_16_t ll[64];
  q16_16_t top = INT32_MIN;
  for (int k = 0; k < tries_; k++) {
    cand[k] = draw();
    ll[k] = ir_->Evaluate(scan_, cand[k].x_um, cand[k].y_um, cand[k].theta);
    top = std::max(top, ll[k]);
  }
  // Draw one in proportion to 2^(ll - top) (Q0.32 weights).
  uint64_t w[64], total = 0;
  for (int k = 0; k < tries_; k++) {
    const int64_t e = static_cast<int64_t>(ll[k]) - top;
    total += fx::Exp2Neg(e < INT32_MIN ? INT32_MIN : static_cast<q16_16_t>(e));
    w[k] = total;
  }
  const uint64_t u = rng->Below64(total);
  int k = 0;
  while (w[k] <= u) k++;
  return cand[k];
}

Pose ScanGuidedSampler::Sample(Rng* rng) const {
  return Pick([this, rng] { return map_->SampleFree(rng); }, rng);
}

Pose ScanGuidedSampler::SampleNear(const Pose& c, int32_t sd_xy_um, int64_t sd_theta_urad,
                                   Rng* rng) const {
  return Pick([&] { return map_->SampleNear(c, sd_xy_um, sd_theta_urad, rng); }, rng);
}

Localiser::Localiser(const mapping::CellMap& map, const LocaliserConfig& config)
    : cfg_(config),
      curve_(config.ir_curve),
      map_(std::make_unique<BeamMap>(map, WithRange(config.beam_map, config.ir.max_range_um),
                                     &curve_)),
      ir_(std::make_unique<IrBeamModel>(map_.get(), curve_, config.ir)),
      motion_(config.motion),
      filter_(config.filter),
      calibration_(config.odom_calibration),
      min_rot_a32_(Angle32FromMdeg(config.update_min_rot_mdeg)) {
  LampModelParams lamp = config.lamp;
  lamp.sensors = config.ir.sensors;
  lamp_ = std::make_unique<LampModel>(map_.get(), lamp);
  if (map_->free_cell_count() == 0)
    throw std::invalid_argument("Localiser: the map has no free space for the robot");
  const IrFloorParams& f = cfg_.ir_floor;
  if (f.max_raw < 0 || f.max_raw > 1023 || f.initial_raw < 0 || f.initial_raw > f.max_raw ||
      f.ema_shift < 0 || f.ema_shift > 12 || f.rise_q8 < 0 || f.fall_q8 < 0 ||
      f.rise_window_raw < 0 || f.settle_readings < 0 || f.clear_um < 0)
    throw std::invalid_argument("Localiser: bad ir_floor parameters");
  const IrGainParams& g = cfg_.ir_gain;
  if (g.shift < 0 || g.shift > 12 || g.min_q8 < 1 || g.max_q8 < g.min_q8 || g.max_q8 > 1024 ||
      g.min_signal_raw < 1 || g.max_range_um < 0)
    throw std::invalid_argument("Localiser: bad ir_gain parameters");
  far_raw_ = ir_->curve().points().back().raw;
  for (int32_t& v : floor_q8_) v = f.initial_raw * 256;
  for (int32_t& v : gain_q16_) v = 65536;
  if (!cfg_.ir_calibration.empty()) {
    if (cfg_.ir_calibration.size() != cfg_.ir.sensors.size())
      throw std::invalid_argument("Localiser: ir_calibration needs one entry per IR sensor");
    for (size_t j = 0; j < cfg_.ir_calibration.size(); j++) {
      const IrSensorCalibration& c = cfg_.ir_calibration[j];
      if (!IrCalibrationValid(c))
        throw std::invalid_argument("Localiser: ir_calibration of sensor " + std::to_string(j) +
                                    " out of bounds");
      shape_.emplace_back(c);
      floor_q8_[j] = std::min(c.floor_raw, f.max_raw) * 256;
      floor_near_[j] = f.settle_readings;
    }
    floors_seeded_ = true;  // the calibration's floors, not the first readings
  }
}

int32_t Localiser::ReferenceQ8(int j, int32_t reflected_q8) const {
  if (shape_.empty() || reflected_q8 <= 0) return reflected_q8;
  return shape_[static_cast<size_t>(j)].ToReference((reflected_q8 + 128) >> 8) * 256;
}

uint16_t Localiser::Calibrated(int j, uint16_t raw) const {
  const IrFloorParams& f = cfg_.ir_floor;
  if (raw >= f.saturated_raw) return IrBeamModel::kIgnore;
  if (!f.enabled) return raw;
  int32_t reflected = static_cast<int32_t>(raw) - ((floor_q8_[j] + 128) >> 8);
  if (!shape_.empty()) reflected = shape_[static_cast<size_t>(j)].ToReference(reflected);
  if (cfg_.ir_gain.enabled) reflected = reflected * 65536 / gain_q16_[j];
  const int32_t v = reflected + far_raw_;
  return static_cast<uint16_t>(std::clamp(v, 0, 1022));
}

void Localiser::TrackFloors(const uint16_t* ir_raw, int n) {
  const IrFloorParams& f = cfg_.ir_floor;
  const Pose& at = estimate_.mean;
  const int64_t c = angle32_cos(at.theta), sn = angle32_sin(at.theta);
  // The model's cone (BeamMapParams: rnr-sdk's 30 deg unless configured).
  const uint32_t half_cone = Angle32FromMdeg(cfg_.beam_map.cone_half_mdeg);
  const IrGainParams& g = cfg_.ir_gain;
  for (int j = 0; j < n; j++) {
    if ((ignored_mask_ >> j) & 1u) continue;  // a reading not believed teaches nothing
    const int32_t raw_q8 = static_cast<int32_t>(ir_raw[j]) * 256;
    int32_t& fl = floor_q8_[j];
    if (g.enabled && estimate_.confident && ir_raw[j] < f.saturated_raw) {
      const IrSensorPose& sp = cfg_.ir.sensors[static_cast<size_t>(j)];
      const int32_t sx = at.x_um + static_cast<int32_t>((c * sp.x_um - sn * sp.y_um) >> 30);
      const int32_t sy = at.y_um + static_cast<int32_t>((sn * sp.x_um + c * sp.y_um) >> 30);
      const int32_t r = map_->Range(sx, sy, at.theta + sp.theta);
      if (r != BeamMap::kNoHit && r <= g.max_range_um) {
        const int32_t expected = curve_.RawAt(r) - far_raw_;
        if (expected >= g.min_signal_raw) {
          const int32_t measured_q8 = ReferenceQ8(j, raw_q8 - fl);
          const int32_t ratio_q16 =
              std::clamp(measured_q8 * 256 / expected, g.min_q8 * 256, g.max_q8 * 256);
          gain_q16_[j] += (ratio_q16 - gain_q16_[j]) / (1 << g.shift);
        }
      }
    }
    const bool near = std::abs(raw_q8 - fl) <= f.rise_window_raw * 256;
    if (near && floor_near_[j] < f.settle_readings) floor_near_[j]++;
    if (raw_q8 < fl) {
      fl -= std::max(f.fall_q8, (fl - raw_q8) / 4);
    } else if (raw_q8 > fl) {
      if (!near && floor_near_[j] >= f.settle_readings) continue;  // an obstacle, not floor
      if (estimate_.confident) {
        const IrSensorPose& sp = cfg_.ir.sensors[static_cast<size_t>(j)];
        const int32_t sx = at.x_um + static_cast<int32_t>((c * sp.x_um - sn * sp.y_um) >> 30);
        const int32_t sy = at.y_um + static_cast<int32_t>((sn * sp.x_um + c * sp.y_um) >> 30);
        const uint32_t h = at.theta + sp.theta;
        bool clear = true;
        for (uint32_t a : {h - half_cone, h, h + half_cone})
          clear = clear && map_->CastExact(sx, sy, a, f.clear_um) == BeamMap::kNoHit;
        if (!clear) continue;  // an obstacle in view explains the reading
      }
      fl += std::min(f.rise_q8, (raw_q8 - fl) >> f.ema_shift);
    }
    fl = std::clamp(fl, 0, f.max_raw * 256);
  }
}

uint16_t Localiser::PinnedDirections(const Pose& at) const {
  const int64_t c = angle32_cos(at.theta), sn = angle32_sin(at.theta);
  uint16_t mask = 0;
  for (size_t j = 0; j < cfg_.ir.sensors.size() && j < IrBeamModel::kMaxSensors; j++) {
    if ((ignored_mask_ >> j) & 1u) continue;
    const IrSensorPose& sp = cfg_.ir.sensors[j];
    const int32_t sx = at.x_um + static_cast<int32_t>((c * sp.x_um - sn * sp.y_um) >> 30);
    const int32_t sy = at.y_um + static_cast<int32_t>((sn * sp.x_um + c * sp.y_um) >> 30);
    const uint32_t h = at.theta + sp.theta;
    const int32_t r = map_->Range(sx, sy, h);
    if (r == BeamMap::kNoHit || r > cfg_.pin_range_um) continue;
    mask = static_cast<uint16_t>(mask | (1u << (((h + 0x08000000u) >> 28) & 15u)));
  }
  return mask;
}

void Localiser::StartAt(const Pose& pose) {
  const uint32_t n = std::clamp(cfg_.start_particles, cfg_.filter.n_min, cfg_.filter.n_max);
  filter_.InitGaussian(
      pose, cfg_.start_sd_xy_um,
      UradFromAngle32(static_cast<int32_t>(Angle32FromMdeg(cfg_.start_sd_theta_mdeg))), n);
  settled_ = cfg_.confident_after_updates;
  global_start_ = false;
  calibration_.DropAnchor();  // the fit is the robot's and stays
  estimate_ = filter_.ComputeEstimate(estimate_.t_ms);
}

void Localiser::StartGlobal() {
  filter_.InitUniform(*map_, cfg_.filter.n_max);
  global_start_ = true;
  settled_ = 0;
  calibration_.DropAnchor();
  estimate_ = filter_.ComputeEstimate(estimate_.t_ms);
}

bool Localiser::Update(uint32_t t_ms, const Pose& odom, const uint16_t* ir_raw, int n_ir) {
  if (!floors_seeded_ && cfg_.ir_floor.enabled && n_ir > 0) {
    floors_seeded_ = true;
    const int n = std::min(n_ir, static_cast<int>(cfg_.ir.sensors.size()));
    for (int j = 0; j < n; j++)
      floor_q8_[j] = std::min<int32_t>(ir_raw[j], cfg_.ir_floor.max_raw) * 256;
  }
  if (!have_odom_) {
    have_odom_ = true;
    last_odom_ = odom;
    calibrated_odom_ = odom;
    estimate_.t_ms = t_ms;
    return false;
  }
  const int64_t dx = static_cast<int64_t>(odom.x_um) - last_odom_.x_um;
  const int64_t dy = static_cast<int64_t>(odom.y_um) - last_odom_.y_um;
  const int64_t min_d = cfg_.update_min_trans_um;
  const int32_t dth = static_cast<int32_t>(odom.theta - last_odom_.theta);
  if (dx * dx + dy * dy < min_d * min_d && static_cast<uint32_t>(AbsA32(dth)) < min_rot_a32_)
    return false;

  {
    // The filter's search stages run on robot time and travel.
    const uint64_t d2 = static_cast<uint64_t>(dx * dx + dy * dy);
    const uint64_t d = khep_isqrt64(d2);
    filter_.SetMotion(t_ms, static_cast<uint32_t>(std::min<uint64_t>(d, 0xFFFFFFFFu)),
                      static_cast<uint32_t>(AbsA32(dth)));
  }
  if (cfg_.odom_calibration.enabled) {
    // The step as a turn and a signed travel (the sign of its projection
    // on the mid heading: backwards is negative) for the calibration; the
    // motion model gets the step turned by the calibrated heading's offset
    // from the raw one (phi), so a zero correction passes it unchanged.
    const uint32_t mid = last_odom_.theta + static_cast<uint32_t>(dth / 2);
    const int64_t along = dx * angle32_cos(mid) + dy * angle32_sin(mid);
    uint64_t len = khep_isqrt64(static_cast<uint64_t>(dx * dx + dy * dy));
    if (static_cast<uint64_t>(dx * dx + dy * dy) - len * len > len) len++;
    const int64_t ds = along < 0 ? -static_cast<int64_t>(len) : static_cast<int64_t>(len);
    const int64_t info = calibration_.turn_information_rad2();
    if (info > cfg_.calibrated_turn_rad2) {
      motion_.SetAlpha1(static_cast<q16_16_t>(std::max<int64_t>(
          cfg_.calibrated_alpha1, int64_t{cfg_.motion.alpha1} * cfg_.calibrated_turn_rad2 / info)));
    }
    const int32_t turn = calibration_.Corrected(dth, ds);
    calibration_.Step(dth, ds);
    const uint32_t phi = calibrated_odom_.theta - last_odom_.theta;
    const uint32_t phi_mid = phi + static_cast<uint32_t>((turn - dth) / 2);
    const int64_t c = angle32_cos(phi_mid), sn = angle32_sin(phi_mid);
    // The travel scaled by the fitted distance per pulse (exactly as
    // measured until the fit applies).
    const int64_t k = calibration_.DistanceQ16();
    const int64_t sdx = k == 65536 ? dx : (dx * k) >> 16, sdy = k == 65536 ? dy : (dy * k) >> 16;
    Pose next = calibrated_odom_;
    next.x_um = static_cast<int32_t>(next.x_um + ((sdx * c - sdy * sn) >> 30));
    next.y_um = static_cast<int32_t>(next.y_um + ((sdx * sn + sdy * c) >> 30));
    next.theta += static_cast<uint32_t>(turn);
    filter_.Predict(motion_, OdomMotionModel::Input{calibrated_odom_, next});
    calibrated_odom_ = next;
  } else {
    filter_.Predict(motion_, OdomMotionModel::Input{last_odom_, odom});
  }
  last_odom_ = odom;
  IrBeamModel::Input z;
  z.count = std::min(n_ir, IrBeamModel::kMaxSensors);
  for (int j = 0; j < z.count; j++)
    z.raw[j] = (ignored_mask_ >> j) & 1u ? IrBeamModel::kIgnore : Calibrated(j, ir_raw[j]);
  if (cfg_.gate_injection_on_scan) {
    bool sees = false;
    for (int j = 0; j < z.count; j++)
      sees = sees ||
             (z.raw[j] != IrBeamModel::kIgnore && z.raw[j] >= far_raw_ + cfg_.scan_seen_counts);
    filter_.SetScanInformative(sees);
  }
  filter_.Correct(*ir_, z);
  global_start_ = global_start_ && filter_.global_phase();
  const int tries = global_start_                               ? cfg_.start_injection_tries
                    : filter_.stage() != SearchStage::kTracking ? cfg_.global_injection_tries
                                                                : cfg_.injection_tries;
  last_resample_ = filter_.Resample(ScanGuidedSampler(map_.get(), ir_.get(), z, tries));
  estimate_ = filter_.ComputeEstimate(t_ms);
  if (!estimate_.confident || last_resample_.injected > 0)
    settled_ = 0;
  else if (settled_ < cfg_.confident_after_updates)
    settled_++;
  estimate_.confident = estimate_.confident && settled_ >= cfg_.confident_after_updates;
  if (filter_.global_phase()) {
    calibration_.DropAnchor();
  } else {
    const OdomCalibrationParams& c = cfg_.odom_calibration;
    const uint64_t sd_xy =
        khep_isqrt64(static_cast<uint64_t>(estimate_.cov_xx_um2 + estimate_.cov_yy_um2));
    CalibrationAnchor a;
    a.x_um = estimate_.mean.x_um;
    a.y_um = estimate_.mean.y_um;
    a.theta = estimate_.mean.theta;
    a.cov_xx_um2 = estimate_.cov_xx_um2;
    a.cov_xy_um2 = estimate_.cov_xy_um2;
    a.cov_yy_um2 = estimate_.cov_yy_um2;
    const bool anchor =
        estimate_.confident && sd_xy <= static_cast<uint64_t>(c.anchor_sd_xy_um) &&
        estimate_.var_theta_urad2 <= c.anchor_sd_theta_urad * c.anchor_sd_theta_urad;
    if (anchor && c.fit_distance) a.pinned = PinnedDirections(estimate_.mean);
    calibration_.Observe(a, anchor);
  }
  if (cfg_.ir_floor.enabled)
    TrackFloors(ir_raw, std::min(z.count, static_cast<int>(cfg_.ir.sensors.size())));
  updates_++;
  return true;
}

bool Localiser::UpdateLamps(const uint16_t* ambient_raw, int n) {
  n = std::min(n, static_cast<int>(cfg_.ir.sensors.size()));
  dark_.Update(ambient_raw, n);
  if (lamp_->lamp_count() == 0 || updates_ == lamp_seen_update_ || filter_.particles().size() == 0)
    return false;
  lamp_seen_update_ = updates_;
  LampModel::Input z;
  z.count = n;
  for (int k = 0; k < n; k++) {
    z.raw[k] = ambient_raw[k];
    z.dark[k] = dark_.dark_raw(k);
  }
  lamp_ll_.resize(filter_.particles().size());
  const q16_16_t best = lamp_->LogLikelihood(z, filter_.particles(), lamp_ll_.data());
  // Weights only: with the scan marked uninformative the filter leaves its
  // averages (and so its injection and lost decisions) to the IR.
  const bool informative = filter_.scan_informative();
  filter_.SetScanInformative(false);
  filter_.AddLogLikelihood(lamp_ll_.data(), best);
  filter_.SetScanInformative(informative);
  estimate_ = filter_.ComputeEstimate(estimate_.t_ms);
  estimate_.confident = estimate_.confident && settled_ >= cfg_.confident_after_updates;
  lamp_updates_++;
  return true;
}

}  // namespace khep::localisation
