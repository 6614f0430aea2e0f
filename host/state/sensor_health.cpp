#include "khep/state/sensor_health.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace khep::state {
namespace {

// Odometry steps larger than these are jumps (a robot restart rebases the
// odometry), not motion: they prove nothing about a sensor.
constexpr int64_t kMaxStepUm = 50000;
constexpr uint32_t kMaxStepA32 = 1u << 29;  // 45 deg

uint32_t AbsA32(uint32_t d) {
  const int32_t s = static_cast<int32_t>(d);
  return s < 0 ? static_cast<uint32_t>(-static_cast<int64_t>(s)) : static_cast<uint32_t>(s);
}

// floor(sqrt(v)) for v >= 0, exact in integers.
int64_t ISqrt(int64_t v) {
  if (v <= 0) return 0;
  int64_t r = static_cast<int64_t>(std::sqrt(static_cast<double>(v)));
  while (r * r > v) r--;
  while ((r + 1) * (r + 1) <= v) r++;
  return r;
}

}  // namespace

const char* IrFaultName(IrFault f) {
  switch (f) {
    case IrFault::kStuck:
      return "stuck";
    case IrFault::kDead:
      return "dead";
    case IrFault::kNone:
      break;
  }
  return "ok";
}

std::string IrHealthEventText(const IrHealthEvent& e) {
  char buf[192];
  const unsigned long long s = e.t_ms / 1000u;
  const unsigned ms = static_cast<unsigned>(e.t_ms % 1000u);
  if (e.fault == IrFault::kNone) {
    std::snprintf(buf, sizeof(buf), "t %llu.%03u s: IR sensor %d varies again (reads %d): trusted",
                  s, ms, e.sensor, static_cast<int>(e.value_raw));
  } else {
    std::snprintf(buf, sizeof(buf),
                  "t %llu.%03u s: IR sensor %d %s at %d (unchanged over %u deg turned, %lld mm "
                  "driven): ignored",
                  s, ms, e.sensor, IrFaultName(e.fault), static_cast<int>(e.value_raw),
                  static_cast<unsigned>(e.turn_mdeg / 1000u),
                  static_cast<long long>(e.drive_um / 1000));
  }
  return buf;
}

IrHealthMonitor::IrHealthMonitor(const IrHealthParams& params) : p_(params) {
  // mdeg to binary angle units (2^32 per 360000 mdeg), in 64 bits.
  turn_a32_needed_ = (static_cast<uint64_t>(p_.turn_mdeg) << 32) / 360000u;
}

void IrHealthMonitor::Update(uint64_t t_ms, int32_t x_um, int32_t y_um, uint32_t heading_a32,
                             const uint16_t* raw, const int* signal_raw,
                             uint8_t wall_expected_mask) {
  uint64_t dt_ms = 0;
  uint64_t turn = 0;
  int64_t drive = 0;
  if (have_pose_) {
    dt_ms = t_ms >= last_t_ms_ ? t_ms - last_t_ms_ : 0;
    const int64_t dx = static_cast<int64_t>(x_um) - last_x_um_;
    const int64_t dy = static_cast<int64_t>(y_um) - last_y_um_;
    drive = ISqrt(dx * dx + dy * dy);
    if (drive > kMaxStepUm) drive = 0;
    turn = AbsA32(heading_a32 - last_heading_a32_);
    if (turn > kMaxStepA32) turn = 0;
  }
  have_pose_ = true;
  last_t_ms_ = t_ms;
  last_x_um_ = x_um;
  last_y_um_ = y_um;
  last_heading_a32_ = heading_a32;

  for (int k = 0; k < kIrCount; k++) {
    Sensor& s = s_[k];
    const int32_t v = raw[k];
    if (s.fault != IrFault::kNone) s.flagged_ms += dt_ms;

    // The frozen run.
    if (s.run_value < 0 || std::abs(v - s.run_value) > p_.frozen_tolerance_raw) {
      s.run_value = v;
      s.run_turn_a32 = 0;
      s.run_drive_um = 0;
      s.run_wall_samples = 0;
      s.run_samples = 0;
    } else {
      // Saturating: a sensor may stay frozen for hours (flagged, or with
      // nothing to judge it by); the sums only need to pass the thresholds.
      s.run_turn_a32 = std::min<uint64_t>(s.run_turn_a32 + turn, uint64_t{1} << 48);
      s.run_drive_um = std::min<int64_t>(s.run_drive_um + drive, int64_t{1} << 48);
      if (s.run_samples < UINT32_MAX) s.run_samples++;
      bool wall = (wall_expected_mask >> k) & 1u;
      for (int n : {(k + kIrCount - 1) % kIrCount, (k + 1) % kIrCount}) {
        // Only a live neighbour is evidence: not flagged, and its reading
        // changed lately (a stuck one not yet flagged reads "wall" too).
        if (s_[n].fault != IrFault::kNone || s_[n].run_samples >= p_.live_samples) continue;
        wall = wall || signal_raw[n] >= p_.neighbour_signal_raw;
      }
      if (wall && s.run_wall_samples < s.run_samples) s.run_wall_samples++;
    }

    if (s.fault == IrFault::kNone) {
      const bool turned = s.run_turn_a32 >= turn_a32_needed_;
      const bool moved = turned || s.run_drive_um >= p_.drive_um;
      IrFault f = IrFault::kNone;
      // Driving alone (no full turn) proves a stuck sensor only if its
      // neighbours mostly disagree: a sensor pressed against a wall the
      // robot slides along has a neighbour that sees the wall too.
      const bool neighbours_disagree = uint64_t{2} * s.run_wall_samples <= s.run_samples;
      if (s.run_value >= p_.stuck_min_raw && (turned || (moved && neighbours_disagree))) {
        f = IrFault::kStuck;
      } else if (s.run_value < p_.stuck_min_raw && moved && s.run_wall_samples >= p_.wall_samples) {
        f = IrFault::kDead;
      }
      if (f != IrFault::kNone) {
        s.fault = f;
        (f == IrFault::kStuck ? s.stuck_flags : s.dead_flags)++;
        s.changes = 0;
        s.last_change_ms = t_ms;
        mask_ = static_cast<uint8_t>(mask_ | (1u << k));
        IrHealthEvent e;
        e.t_ms = t_ms;
        e.sensor = k;
        e.fault = f;
        e.value_raw = s.run_value;
        e.turn_mdeg =
            static_cast<uint32_t>(std::min<uint64_t>((s.run_turn_a32 * 360000u) >> 32, UINT32_MAX));
        e.drive_um = s.run_drive_um;
        events_.push_back(e);
      }
    } else if (s.last_raw >= 0 && std::abs(v - s.last_raw) > p_.frozen_tolerance_raw) {
      // Recovery: changes in quick succession, as a live sensor's noise gives.
      s.changes = t_ms - s.last_change_ms > p_.recover_window_ms ? 1 : s.changes + 1;
      s.last_change_ms = t_ms;
      if (s.changes >= p_.recover_changes) {
        s.fault = IrFault::kNone;
        s.recoveries++;
        mask_ = static_cast<uint8_t>(mask_ & ~(1u << k));
        IrHealthEvent e;
        e.t_ms = t_ms;
        e.sensor = k;
        e.fault = IrFault::kNone;
        e.value_raw = v;
        events_.push_back(e);
      }
    }
    s.last_raw = v;
  }
}

}  // namespace khep::state
