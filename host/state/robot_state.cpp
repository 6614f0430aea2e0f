#include "khep/state/robot_state.hpp"

#include <algorithm>
#include <cmath>

namespace khep::state {

Pose2 MapFromOdometry(const Pose2& start, const PoseFx& odom) {
  const double c = std::cos(start.theta_rad), s = std::sin(start.theta_rad);
  const double x = odom.x_um * 1e-6, y = odom.y_um * 1e-6;
  Pose2 p;
  p.x_m = start.x_m + c * x - s * y;
  p.y_m = start.y_m + s * x + c * y;
  p.theta_rad = WrapAngle(start.theta_rad + RadFromAngle32(odom.theta));
  return p;
}

Tracker::Tracker(const TrackerConfig& config)
    : config_(config), dr_(config.odom), health_(config.health), ir_baseline_(config.ir_baseline) {
  state_.dead_reckoning = state_.pose = config_.start;
}

void Tracker::OnAmbient(const ::khep_ambient& a) {
  ambient_frames_++;
  for (int i = 0; i < kIrCount; i++) state_.ambient[i] = a.ambient[i];
  ambient_pending_ = true;
}

double Tracker::telemetry_rate_hz() const {
  if (recent_.size() < 2) return 0.0;
  uint64_t span = recent_.back() - recent_.front();
  return span ? 1000.0 * static_cast<double>(recent_.size() - 1) / static_cast<double>(span) : 0.0;
}

void Tracker::AdvanceTime(uint32_t robot_t_ms) {
  const uint64_t before_ms = state_.t_ms;
  if (!have_time_) {
    offset_ms_ = 0;
  } else if (robot_t_ms < last_robot_t_ms_) {
    // The robot restarted: its clock and counters began again at 0.
    restarts_++;
    offset_ms_ = static_cast<int64_t>(state_.t_ms) + period_ms_ - static_cast<int64_t>(robot_t_ms);
    dr_.Rebase();
  }
  last_robot_t_ms_ = robot_t_ms;
  const int64_t m = static_cast<int64_t>(robot_t_ms) + offset_ms_;
  state_.t_ms = m > 0 ? static_cast<uint64_t>(m) : 0;
  state_.dt_ms = have_time_
                     ? static_cast<uint32_t>(std::min<uint64_t>(state_.t_ms - before_ms, 60000))
                     : period_ms_;
  have_time_ = true;
  telemetry_++;
  recent_.push_back(state_.t_ms);
  while (recent_.size() > 1 && recent_.back() - recent_.front() > 1000) {
    recent_.pop_front();
  }
}

void Tracker::RefineIr(uint8_t wall_expected_mask) {
  RobotState& s = state_;
  // The one IR floor estimate: the lower envelope of the raw readings,
  // which the health monitor's neighbour test and the behaviours share.
  control::IrReadings raw{};
  for (int i = 0; i < kIrCount; i++) raw[i] = s.ir_raw[i];
  ir_baseline_.Update(raw, s.dt_ms);
  const control::IrSignals raw_sig = ir_baseline_.Signals(raw);
  health_.Update(s.t_ms, s.odom.x_um, s.odom.y_um, s.odom.theta, s.ir_raw.data(), raw_sig.data(),
                 wall_expected_mask);
  s.ignored_mask = health_.ignored_mask();
  // A flagged sensor reads its floor (no signal).
  control::IrReadings ir{};
  for (int i = 0; i < kIrCount; i++) {
    s.ir[i] = (s.ignored_mask >> i) & 1u
                  ? static_cast<uint16_t>(std::max(0.0, std::floor(ir_baseline_.baseline(i))))
                  : s.ir_raw[i];
    ir[i] = s.ir[i];
  }
  const control::IrSignals sig = ir_baseline_.Signals(ir);
  s.ir_signal = sig;
  for (int i = 0; i < kIrCount; i++) {
    s.ir_ref[i] = static_cast<uint16_t>(std::clamp(sig[i] + config_.ir_curve_floor_raw, 0, 1023));
  }
}

const RobotState& Tracker::OnTelemetry(const ::khep_telemetry& t, bool stock,
                                       uint8_t wall_expected_mask) {
  AdvanceTime(t.t_ms);
  RobotState& s = state_;
  s.left_pulses = t.left_pulses;
  s.right_pulses = t.right_pulses;
  for (int i = 0; i < kIrCount; i++) s.ir_raw[i] = t.ir[i];
  s.has_ambient = ambient_pending_;
  ambient_pending_ = false;

  dr_.Update(t.left_pulses, t.right_pulses);
  const PoseFx dr = dr_.pose();
  s.odom = {dr.x_um, dr.y_um, dr_.heading_a32()};
  s.dead_reckoning = s.pose = MapFromOdometry(config_.start, dr);
  if (!stock) {
    s.firmware_pose = {t.x_um, t.y_um, static_cast<angle32_t>(t.heading) << 16};
    s.firmware_pose_valid = true;
  }
  RefineIr(wall_expected_mask);
  return s;
}

const Pose2& Tracker::Extrapolate(const PoseFx& estimate, bool estimate_updated) {
  extrapolator_.Update(state_.odom, estimate_updated);
  state_.pose = extrapolator_.PoseNow(estimate, state_.odom);
  return state_.pose;
}

}  // namespace khep::state
