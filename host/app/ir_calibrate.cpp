#include "khep/app/ir_calibrate.hpp"

#include <algorithm>
#include <cmath>

#include "khep/mapping/cell_map.hpp"

namespace khep::app {
namespace {

constexpr double kPi = 3.14159265358979323846;
// The robot's body radius (hardware sheet section 1: 70 mm across).
constexpr double kBodyRadiusM = 0.035;
// Gaps between the body and the wall at which the robot sweeps, m. The
// nearest puts the front sensors about 10 mm from the wall (the curve's
// steep part), the farthest leaves only the far end of the curve in view.
constexpr double kGapsM[] = {0.010, 0.025, 0.045};
constexpr size_t kGaps = sizeof(kGapsM) / sizeof(kGapsM[0]);
constexpr double kWallSearchM = 0.5;      // the nearest wall must be this near the start
constexpr int32_t kFarRangeUm = 120000;   // "nothing in view" beyond this
constexpr double kFitMinSignal = 5;       // gain and exponent from bins of this much signal up
constexpr double kSaturatedMean = 800;    // bins above: clipping near 1023 biases the mean
constexpr uint16_t kSaturatedRaw = 1000;  // readings left out (as the localiser does)
// Speeds, SET_SPEED units (pulses per 10 ms: 8 mm/s a unit at 0.08 mm per
// pulse): slow, so a 20 ms reading period sees the range change by under a
// millimetre and the heading by under a degree.
constexpr int kDriveUnits = 3;
constexpr int kSweepUnits = 2;
constexpr double kStepRad = 5 * kPi / 180;
constexpr uint64_t kHoldMs = 200;
constexpr uint64_t kSettleMs = 80;  // of the hold: the wheels stop, the readings catch up
// The fit's noise model per reading (the host's defaults: 10 % relative,
// 6 counts of floor noise).
constexpr double kRelNoise = 0.10;
constexpr double kFloorNoiseRaw = 6;

double Wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

}  // namespace

int IrRangeBins::BinOf(double s) {
  if (!(s > 0)) return kBins;
  const int b = static_cast<int>(std::floor(16 * std::log2(std::max(1.0, s))));
  return std::min(kBins - 1, b);
}

IrSensorFit FitIrSensor(const IrRangeBins& b, const mapping::IrResponse& curve,
                        const localisation::IrSensorCalibration& prior) {
  IrSensorFit f;
  f.cal = prior;
  (void)curve;
  const double s0 = localisation::kIrShapeRefSignalRaw;
  const size_t none = IrRangeBins::kBins;
  f.far_samples = b.count[none];
  double floor = prior.floor_raw;
  if (b.count[none] >= 20) {
    floor = b.sum[none] / b.count[none];
    f.floor_fitted = true;
    f.cal.floor_raw = static_cast<int32_t>(std::lround(std::clamp(floor, 0.0, 600.0)));
  }
  // Weighted least squares of y = a + g x.
  double sw = 0, sx = 0, sy = 0;
  struct Point {
    double x, y, w, s_ref, mean;
    uint32_t n;
  };
  std::vector<Point> pts;
  for (int k = 0; k < IrRangeBins::kBins; k++) {
    const uint32_t n = b.count[static_cast<size_t>(k)];
    if (n == 0) continue;
    const double mean = b.sum[static_cast<size_t>(k)] / n;
    const double s_ref = b.signal[static_cast<size_t>(k)] / n;
    const double signal = mean - floor;
    if (s_ref < kFitMinSignal || signal < 3 || mean > kSaturatedMean) continue;
    const double var =
        kRelNoise * kRelNoise + (kFloorNoiseRaw / signal) * (kFloorNoiseRaw / signal);
    Point p{std::log(s_ref / s0), std::log(signal / s0), n / var, s_ref, mean, n};
    pts.push_back(p);
    sw += p.w;
    sx += p.w * p.x;
    sy += p.w * p.y;
    f.near_samples += n;
  }
  if (pts.size() < 2 || f.near_samples < 30) return f;
  const double mx = sx / sw, my = sy / sw;
  double sxx = 0, sxy = 0;
  for (const Point& p : pts) {
    sxx += p.w * (p.x - mx) * (p.x - mx);
    sxy += p.w * (p.x - mx) * (p.y - my);
  }
  double g = prior.exponent_q16 / 65536.0;
  // A spread of under 0.3 in log signal (a factor 1.35) cannot tell a
  // shape from noise: the gain alone.
  if (sxx / sw >= 0.3 * 0.3 && pts.size() >= 4) {
    g = std::clamp(sxy / sxx, 0.5, 2.5);
    f.exponent_fitted = true;
    f.cal.exponent_q16 = static_cast<int32_t>(std::lround(g * 65536.0));
  }
  const double gain = std::clamp(std::exp(my - g * mx), 0.25, 4.0);
  f.gain_fitted = true;
  f.cal.gain_q16 = static_cast<int32_t>(std::lround(gain * 65536.0));
  double se = 0, sn = 0;
  for (const Point& p : pts) {
    const double model = floor + gain * s0 * std::pow(p.s_ref / s0, g);
    se += p.n * (p.mean - model) * (p.mean - model);
    sn += p.n;
  }
  f.rms_misfit_raw = std::sqrt(se / sn);
  return f;
}

IrCalibrationRoutine::IrCalibrationRoutine(const Config& config, const WorldInfo& world)
    : config_(config), curve_(config.ir_model.curve) {
  if (!world.has_map)
    throw ConfigError("khepd calibrate needs a world with a map (give --world W or --sim W)");
  localisation::BeamMapParams bp;
  bp.max_range_um = kFarRangeUm;
  bp.cone_reach_um = kFarRangeUm + 10000;
  bp.dir_bits = 4;  // the ray table is not used: exact casts only (ExpectedSignal)
  try {
    map_ = std::make_unique<localisation::BeamMap>(mapping::ToCellMap(world.map), bp, &curve_);
  } catch (const std::exception& e) {
    throw ConfigError(world.map_path + ": khepd calibrate cannot use this map: " + e.what());
  }
  mounts_ = config.ir_geometry == IrGeometry::kPlayer ? localisation::PlayerIrSensorPoses()
                                                      : localisation::KheperaIrSensorPoses();
  bins_.resize(mounts_.size());
  start_ = {world.start_x_m, world.start_y_m, world.start_theta_rad};
  // The nearest wall from the start: the shortest of 360 exact casts.
  double best = kWallSearchM * 2;
  for (int k = 0; k < 360; k++) {
    const double h = k * kPi / 180;
    const int32_t r = map_->CastExact(UmFromM(start_.x_m), UmFromM(start_.y_m), Angle32FromRad(h),
                                      UmFromM(kWallSearchM));
    if (r != localisation::BeamMap::kNoHit && r * 1e-6 < best) {
      best = r * 1e-6;
      wall_heading_rad_ = h;
    }
  }
  if (best > kWallSearchM) {
    throw ConfigError(world.path + ": no wall within " + std::to_string(kWallSearchM).substr(0, 3) +
                      " m of the start pose: khepd calibrate needs one to measure against "
                      "(move the start nearer a wall)");
  }
  wall_distance_m_ = best;
  if (best - kBodyRadiusM < kGapsM[0]) {
    throw ConfigError(world.path + ": the start pose is " +
                      std::to_string(static_cast<int>((best - kBodyRadiusM) * 1000)) +
                      " mm from a wall: khepd calibrate needs at least 10 mm to turn in");
  }
}

IrCalibrationRoutine::~IrCalibrationRoutine() = default;

const char* IrCalibrationRoutine::phase_name() const {
  switch (phase_) {
    case Phase::kFace:
      return "calibrate: face the wall";
    case Phase::kApproach:
      return "calibrate: approach";
    case Phase::kSweep:
      return "calibrate: sweep";
    case Phase::kBack:
      return "calibrate: back off";
    case Phase::kDone:
      return "calibrate: done";
  }
  return "?";
}

void IrCalibrationRoutine::Record(const Pose2& pose, const uint16_t* ir_raw, int n) {
  for (int j = 0; j < n && j < static_cast<int>(mounts_.size()); j++) {
    if (ir_raw[j] >= kSaturatedRaw) continue;
    const double e = ExpectedSignal(pose, j);
    bins_[static_cast<size_t>(j)].Add(e, ir_raw[j]);
  }
}

double IrCalibrationRoutine::ExpectedSignal(const Pose2& pose, int j) const {
  const localisation::IrSensorPose& m = mounts_[static_cast<size_t>(j)];
  const double c = std::cos(pose.theta_rad), s = std::sin(pose.theta_rad);
  const double mx = m.x_um * 1e-6, my = m.y_um * 1e-6;
  const int32_t sx = UmFromM(pose.x_m + c * mx - s * my);
  const int32_t sy = UmFromM(pose.y_m + s * mx + c * my);
  const double axis = pose.theta_rad + static_cast<int32_t>(m.theta) * (kPi / 2147483648.0);
  const int n = config_.ir_model.rays;
  const double half = config_.ir_model.cone_deg * kPi / 360;
  const double far = curve_.points().back().raw;
  double sum = 0, wsum = 0;
  for (int k = 0; k < n; k++) {
    const double a = n == 1 ? 0 : -half + 2 * half * k / (n - 1);
    // BeamMapParams' weights: exp(-2 (a / half)^2).
    const double w = n == 1 || half == 0 ? 1 : std::exp(-2 * (a / half) * (a / half));
    wsum += w;
    const int32_t r = map_->CastExact(sx, sy, Angle32FromRad(axis + a), kFarRangeUm);
    if (r == localisation::BeamMap::kNoHit) continue;
    const double along_um = r * std::cos(a);
    sum += w * std::max(0.0, curve_.RawAt(static_cast<int32_t>(along_um)) - far);
  }
  return wsum > 0 ? sum / wsum : 0;
}

IrCalibrationRoutine::Command IrCalibrationRoutine::TurnTo(double target, const Pose2& pose,
                                                           bool* there) const {
  const double err = Wrap(target - pose.theta_rad);
  *there = std::fabs(err) < kPi / 180;
  if (*there) return {};
  const int u = std::fabs(err) > 10 * kPi / 180 ? kDriveUnits : 1;
  return err > 0 ? Command{-u, u} : Command{u, -u};
}

// A sweep starts where the robot stands, holding first (after the
// approach and after each back-off alike).
void IrCalibrationRoutine::StartSweep(uint64_t t_ms, const Pose2& pose) {
  phase_ = Phase::kSweep;
  sweep_leg_ = 0;
  sweep_turned_rad_ = Wrap(pose.theta_rad - wall_heading_rad_);
  step_target_rad_ = sweep_turned_rad_;
  holding_ = true;
  hold_from_ms_ = t_ms;
}

IrCalibrationRoutine::Command IrCalibrationRoutine::Step(uint64_t t_ms, const Pose2& pose,
                                                         const uint16_t* ir_raw, int n) {
  if (phase_ == Phase::kDone) return {};
  if ((phase_ == Phase::kSweep && holding_ && t_ms >= hold_from_ms_ + kSettleMs) ||
      phase_ == Phase::kBack)
    Record(pose, ir_raw, n);
  // Unwrapped heading relative to the wall's.
  if (!have_last_) {
    have_last_ = true;
    last_theta_ = pose.theta_rad;
  }
  sweep_turned_rad_ += Wrap(pose.theta_rad - last_theta_);
  last_theta_ = pose.theta_rad;
  const double ch = std::cos(wall_heading_rad_), sh = std::sin(wall_heading_rad_);
  const double along = (pose.x_m - start_.x_m) * ch + (pose.y_m - start_.y_m) * sh;
  const double gap = wall_distance_m_ - along - kBodyRadiusM;
  switch (phase_) {
    case Phase::kFace: {
      bool there = false;
      const Command c = TurnTo(wall_heading_rad_, pose, &there);
      if (!there) return c;
      phase_ = Phase::kApproach;
      return {};
    }
    case Phase::kApproach: {
      if (gap > kGapsM[0]) {
        // Steer on the wall's heading while driving at it.
        const double err = Wrap(wall_heading_rad_ - pose.theta_rad);
        const int trim = err > kPi / 90 ? 1 : (err < -kPi / 90 ? -1 : 0);
        const int v = gap > 0.03 ? kDriveUnits : 1;
        return {v - trim, v + trim};
      }
      StartSweep(t_ms, pose);
      return {};
    }
    case Phase::kSweep: {
      // Legs: to +180 deg, to -180 deg (a whole turn right), back to 0.
      static constexpr double kLegRad[] = {kPi, -kPi, 0};
      const double target = kLegRad[sweep_leg_];
      const bool left = sweep_leg_ != 1;
      if (holding_) {
        if (t_ms < hold_from_ms_ + kHoldMs) return {};
        holding_ = false;
        step_target_rad_ += left ? kStepRad : -kStepRad;
        if (left ? step_target_rad_ > target : step_target_rad_ < target) step_target_rad_ = target;
      }
      const double err = step_target_rad_ - sweep_turned_rad_;
      if (left ? err > 0 : err < 0) {
        const int u = std::fabs(err) > 2 * kPi / 180 ? kSweepUnits : 1;
        return left ? Command{-u, u} : Command{u, -u};
      }
      if (std::fabs(step_target_rad_ - target) > 1e-9) {
        holding_ = true;
        hold_from_ms_ = t_ms;
        return {};
      }
      if (++sweep_leg_ < 3) {
        holding_ = true;  // the end of a leg is a stop too
        hold_from_ms_ = t_ms;
        return {};
      }
      if (++standoff_ >= kGaps) {
        phase_ = Phase::kDone;
        return {};
      }
      phase_ = Phase::kBack;
      return {};
    }
    case Phase::kBack: {
      if (gap < kGapsM[standoff_]) {
        const double err = Wrap(wall_heading_rad_ - pose.theta_rad);
        const int trim = err > kPi / 90 ? 1 : (err < -kPi / 90 ? -1 : 0);
        return {-1 - trim, -1 + trim};
      }
      StartSweep(t_ms, pose);
      return {};
    }
    case Phase::kDone:
      break;
  }
  return {};
}

std::vector<IrSensorFit> IrCalibrationRoutine::Fit() const {
  std::vector<IrSensorFit> out;
  const localisation::IrSensorCalibration prior;
  for (const IrRangeBins& b : bins_) out.push_back(FitIrSensor(b, curve_, prior));
  return out;
}

}  // namespace khep::app
