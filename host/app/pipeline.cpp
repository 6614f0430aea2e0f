#include "pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "export.hpp"

namespace khep::app {
namespace {

::khep_odom_params OdomParams(const Config& c) {
  ::khep_odom_params p;
  p.wheel_base_um = c.wheel_base_um;
  p.pulse_nm = c.pulse_nm;
  return p;
}

std::string PoseText(const PoseUm& p) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "x_mm=%.3f y_mm=%.3f heading_deg=%.3f",
                p.x_um / 1000.0, p.y_um / 1000.0, p.heading * (360.0 / 65536.0));
  return buf;
}

}  // namespace

Pipeline::Pipeline(const Config& config)
    : config_(config), dr_(OdomParams(config)) {}

void Pipeline::Digest(const link::Message& m) {
  uint8_t buf[KHEP_MAX_PAYLOAD + 9];
  buf[0] = link::IdOf(m);
  for (int i = 0; i < 8; i++) {
    buf[1 + i] = static_cast<uint8_t>(mission_t_ms_ >> (8 * i));
  }
  size_t n = 9 + link::PackPayload(m, buf + 9);
  for (size_t i = 0; i < n; i++) {
    digest_ = (digest_ ^ buf[i]) * 1099511628211ull;  // FNV-1a 64
  }
}

double Pipeline::telemetry_rate_hz() const {
  if (recent_.size() < 2) return 0.0;
  uint64_t span = recent_.back() - recent_.front();
  return span ? 1000.0 * static_cast<double>(recent_.size() - 1) /
                    static_cast<double>(span)
              : 0.0;
}

void Pipeline::OnEvent(const link::LinkEvent& e, std::vector<link::Message>* out) {
  if (const auto* up = std::get_if<link::SessionUp>(&e)) {
    session_up_ = true;
    protocol_ = up->protocol;
    sessions_++;
    if (up->protocol == link::Protocol::kBinary && up->info.period_ms) {
      period_ms_ = up->info.period_ms;
    }
    if (up->protocol == link::Protocol::kStock) {
      fw_pose_valid_ = false;
    }
    have_cmd_ = false;  // the robot may have stopped: command again at once
    return;
  }
  if (std::holds_alternative<link::SessionDown>(e)) {
    session_up_ = false;
    downs_++;
    return;
  }
  const auto& rx = std::get<link::Received>(e);
  if (!session_up_) {
    return;  // frames before the handshake completed carry no decision
  }
  if (const auto* t = std::get_if<::khep_telemetry>(&rx.message)) {
    OnTelemetry(*t, rx.stock, out);
  } else if (std::holds_alternative<::khep_ambient>(rx.message)) {
    ambient_++;
  } else if (const auto* f = std::get_if<::khep_fault>(&rx.message)) {
    faults_++;
    if (f->code == KHEP_FAULT_WATCHDOG) watchdog_faults_++;
  }
}

void Pipeline::OnTelemetry(const ::khep_telemetry& t, bool stock,
                           std::vector<link::Message>* out) {
  // 1. Mission time.
  if (!have_time_) {
    offset_ms_ = -static_cast<int64_t>(t.t_ms);
    have_time_ = true;
  } else if (t.t_ms < last_robot_t_ms_) {
    // The robot restarted: its clock and counters began again at 0.
    restarts_++;
    offset_ms_ = static_cast<int64_t>(mission_t_ms_) + period_ms_ -
                 static_cast<int64_t>(t.t_ms);
    dr_.Rebase();
  }
  last_robot_t_ms_ = t.t_ms;
  int64_t m = static_cast<int64_t>(t.t_ms) + offset_ms_;
  mission_t_ms_ = m > 0 ? static_cast<uint64_t>(m) : 0;
  telemetry_++;
  recent_.push_back(mission_t_ms_);
  while (recent_.size() > 1 && recent_.back() - recent_.front() > 1000) {
    recent_.pop_front();
  }

  // 2. Dead reckoning beside the firmware's pose.
  dr_.Update(t.left_pulses, t.right_pulses);
  if (!stock) {
    fw_pose_.x_um = t.x_um;
    fw_pose_.y_um = t.y_um;
    fw_pose_.heading = t.heading;
    fw_pose_valid_ = true;
  }
  if (host_tum_) {
    PoseUm p = dr_.pose();
    log::WriteTumLine(*host_tum_, mission_t_ms_, p.x_um, p.y_um, p.heading);
  }
  if (firmware_tum_ && !stock) {
    log::WriteTumLine(*firmware_tum_, mission_t_ms_, t.x_um, t.y_um, t.heading);
  }

  // 3., 4. Localisation and mapping plug in here (later issues).

  // 5., 6. Behaviour and command.
  Decide(t, out);
}

void Pipeline::Decide(const ::khep_telemetry& t, std::vector<link::Message>* out) {
  int left = 0;
  int right = 0;
  if (config_.drive_mode == DriveMode::kWander) {
    // Braitenberg-style avoidance on the proximity sensors (0 left side ..
    // 5 right side, hardware sheet 1), with a spin that persists until the
    // front is clear so corners do not cause dithering.
    const int thr = config_.ir_threshold;
    const int l = std::max({t.ir[0], t.ir[1], t.ir[2]});
    const int r = std::max({t.ir[3], t.ir[4], t.ir[5]});
    const int front = std::max(t.ir[2], t.ir[3]);
    if (front > thr || (spin_ != 0 && std::max({t.ir[1], t.ir[2], t.ir[3], t.ir[4]}) > thr / 2)) {
      if (spin_ == 0) spin_ = l >= r ? 1 : -1;
      left = spin_ * config_.turn;
      right = -spin_ * config_.turn;
    } else {
      spin_ = 0;
      left = right = config_.cruise;
      if (l > thr && l >= r) {
        left += config_.turn;
        right -= config_.turn;
      } else if (r > thr) {
        left -= config_.turn;
        right += config_.turn;
      }
    }
  }
  left = std::clamp(left, -127, 127);
  right = std::clamp(right, -127, 127);
  bool changed = !have_cmd_ || left != cmd_left_ || right != cmd_right_;
  bool due = !have_cmd_ ||
             mission_t_ms_ - cmd_t_ms_ >= static_cast<uint64_t>(config_.command_period_ms);
  if (!changed && !due) {
    return;
  }
  ::khep_set_speed s{};
  s.left = static_cast<int16_t>(left);
  s.right = static_cast<int16_t>(right);
  link::Message msg(s);
  out->push_back(msg);
  Digest(msg);
  commands_++;
  have_cmd_ = true;
  cmd_left_ = s.left;
  cmd_right_ = s.right;
  cmd_t_ms_ = mission_t_ms_;
}

std::string Pipeline::Summary() const {
  std::ostringstream o;
  char buf[64];
  o << "telemetry: " << telemetry_ << "\n";
  o << "ambient: " << ambient_ << "\n";
  o << "mission_time_ms: " << mission_t_ms_ << "\n";
  o << "sessions: " << sessions_ << "\n";
  o << "session_downs: " << downs_ << "\n";
  o << "robot_restarts: " << restarts_ << "\n";
  o << "odometry_jumps: " << dr_.jumps() << "\n";
  o << "faults: " << faults_ << " (watchdog " << watchdog_faults_ << ")\n";
  o << "commands: " << commands_ << "\n";
  std::snprintf(buf, sizeof(buf), "0x%016llx", static_cast<unsigned long long>(digest_));
  o << "command_digest: " << buf << "\n";
  o << "robot_constants: wheel_base_um=" << config_.wheel_base_um
    << " pulse_nm=" << config_.pulse_nm << "\n";
  PoseUm h = dr_.pose();
  o << "host_pose: " << PoseText(h) << "\n";
  if (fw_pose_valid_) {
    o << "firmware_pose: " << PoseText(fw_pose_) << "\n";
    double dx = (h.x_um - static_cast<double>(fw_pose_.x_um)) / 1000.0;
    double dy = (h.y_um - static_cast<double>(fw_pose_.y_um)) / 1000.0;
    std::snprintf(buf, sizeof(buf), "%.3f", std::sqrt(dx * dx + dy * dy));
    o << "host_minus_firmware_mm: " << buf << "\n";
  } else {
    o << "firmware_pose: none (stock protocol)\n";
  }
  return o.str();
}

}  // namespace khep::app
