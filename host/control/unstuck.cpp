#include "khep/control/unstuck.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace khep::control {

const char* ToString(StuckReason r) {
  switch (r) {
    case StuckReason::kNone:
      return "none";
    case StuckReason::kStall:
      return "stall";
    case StuckReason::kBlockedAhead:
      return "blocked_ahead";
  }
  return "?";
}

const char* ToString(UnstuckPhase p) {
  switch (p) {
    case UnstuckPhase::kIdle:
      return "idle";
    case UnstuckPhase::kBackOff:
      return "back_off";
    case UnstuckPhase::kTurn:
      return "turn";
    case UnstuckPhase::kDone:
      return "done";
  }
  return "?";
}

void StallDetector::Reset() {
  samples_.clear();
  saturated_ = false;
}

StuckReason StallDetector::Update(uint32_t t_ms, WheelCommand in_effect, int32_t left_pulses,
                                  int32_t right_pulses, const IrReadings& ir) {
  const bool sat = ir[2] >= params_.saturated_raw || ir[3] >= params_.saturated_raw;
  if (sat && !saturated_) saturated_since_ms_ = t_ms;
  saturated_ = sat;
  if (sat && ElapsedMs(t_ms, saturated_since_ms_) >= params_.saturated_ms) {
    return StuckReason::kBlockedAhead;
  }

  // Keep just over one window of samples: the oldest one kept is the
  // reference the encoders are compared with.
  samples_.push_back({t_ms, in_effect, left_pulses, right_pulses});
  while (samples_.size() >= 2 && ElapsedMs(t_ms, samples_[1].t_ms) >= params_.window_ms) {
    samples_.pop_front();
  }
  if (samples_.size() < 2 || ElapsedMs(t_ms, samples_.front().t_ms) < params_.window_ms) {
    return StuckReason::kNone;
  }
  for (int wheel = 0; wheel < 2; ++wheel) {
    double expected = 0;
    int sign = 0;
    bool driven = true;
    for (size_t k = 1; k < samples_.size() && driven; ++k) {
      const int c = wheel == 0 ? samples_[k].cmd.left : samples_[k].cmd.right;
      const int s = c > 0 ? 1 : -1;
      if (std::abs(c) < params_.min_command_units || (sign != 0 && s != sign)) driven = false;
      sign = s;
      // One speed unit is one pulse per 10 ms.
      expected += c * static_cast<double>(ElapsedMs(samples_[k].t_ms, samples_[k - 1].t_ms)) / 10.0;
    }
    // A wheel that was stopped, reversed or crawling at some point in the
    // window says nothing about a stall (the follower turns and brakes).
    if (!driven) continue;
    const Sample& a = samples_.front();
    const int32_t moved =
        wheel == 0 ? PulseDelta(left_pulses, a.left) : PulseDelta(right_pulses, a.right);
    if (moved * sign < params_.moved_fraction * std::fabs(expected)) return StuckReason::kStall;
  }
  return StuckReason::kNone;
}

void Unstuck::Start(uint32_t t_ms, int32_t left_pulses, int32_t right_pulses, int turn_sign) {
  // Stuck again soon after: the same turn would lead to the same place.
  if (started_once_ && ElapsedMs(t_ms, last_start_ms_) <= params_.repeat_window_ms) {
    ++repeats_;
  } else {
    repeats_ = 0;
  }
  started_once_ = true;
  last_start_ms_ = t_ms;
  turn_sign_ = turn_sign < 0 ? -1 : 1;
  turn_goal_rad_ = std::min(params_.turn_rad * (1 + 0.5 * repeats_), params_.turn_max_rad);
  phase_ = UnstuckPhase::kBackOff;
  phase_start_ms_ = t_ms;
  left0_ = left_pulses;
  right0_ = right_pulses;
}

Twist Unstuck::Update(uint32_t t_ms, int32_t left_pulses, int32_t right_pulses, bool rear_blocked) {
  // Progress from the encoders, not the pose estimate: when stuck, the
  // estimate is the thing least to be trusted.
  const double dl = PulseDelta(left_pulses, left0_) * drive_.mm_per_pulse * 1e-3;
  const double dr = PulseDelta(right_pulses, right0_) * drive_.mm_per_pulse * 1e-3;
  const uint32_t in_phase = ElapsedMs(t_ms, phase_start_ms_);
  if (phase_ == UnstuckPhase::kBackOff) {
    if (-(dl + dr) / 2 >= params_.backoff_m || rear_blocked ||
        in_phase >= params_.backoff_timeout_ms) {
      phase_ = UnstuckPhase::kTurn;
      phase_start_ms_ = t_ms;
      left0_ = left_pulses;
      right0_ = right_pulses;
      return {0, turn_sign_ * params_.turn_rad_s};
    }
    return {-params_.backoff_m_s, 0};
  }
  if (phase_ == UnstuckPhase::kTurn) {
    const double turned = (dr - dl) / drive_.wheel_base_m * turn_sign_;
    if (turned >= turn_goal_rad_ || in_phase >= params_.turn_timeout_ms) {
      phase_ = UnstuckPhase::kDone;
      return {};
    }
    return {0, turn_sign_ * params_.turn_rad_s};
  }
  return {};
}

}  // namespace khep::control
