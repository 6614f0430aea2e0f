#include "khep/control/avoidance.hpp"

#include <algorithm>
#include <cmath>

namespace khep::control {

IrBaseline::IrBaseline(const IrBaselineParams& params) : params_(params) {
  baseline_.fill(params_.max_baseline);
}

void IrBaseline::Update(const IrReadings& raw, uint32_t dt_ms) {
  // Minimum tracking with a slow upward creep: the floor is what a sensor
  // reads with nothing in range, and nothing in range is the common case.
  const double rise = params_.rise_per_s * dt_ms / 1000.0;
  for (int i = 0; i < kIrCount; ++i) {
    double b = std::min(baseline_[i] + rise, static_cast<double>(params_.max_baseline));
    baseline_[i] = std::min(b, static_cast<double>(raw[i]));
  }
}

IrSignals IrBaseline::Signals(const IrReadings& raw) const {
  IrSignals s{};
  for (int i = 0; i < kIrCount; ++i) {
    s[i] = std::max(0, static_cast<int>(std::lround(raw[i] - baseline_[i])));
  }
  return s;
}

AvoidanceOutput Avoidance::Apply(const IrSignals& signals, const Twist& want, uint32_t t_ms) {
  AvoidanceOutput out;
  out.twist = want;
  auto& n = out.nearness;
  for (int i = 0; i < kIrCount; ++i) {
    const double span = std::max(params_.stop[i] - params_.caution[i], 1);
    n[i] = std::clamp((signals[i] - params_.caution[i]) / span, 0.0, 1.0);
  }
  out.front = std::max({n[1], n[2], n[3], n[4]});
  out.front_blocked = out.front >= 1;
  out.rear_blocked = std::max(n[6], n[7]) >= 1;

  // Only the motion that can hit something is changed: forward motion by
  // the front half, backing up by the rear pair; the round body turns
  // freely in place.
  if (want.v_m_s > 0) {
    const double push_left = std::max({n[0], n[1], n[2]});
    const double push_right = std::max({n[3], n[4], n[5]});
    const double push = std::max(push_left, push_right);
    if (push > 0) {
      out.active = true;
      double away = push_right - push_left;
      // Head-on, the front pair cancels out: pick a side by the flanks so
      // the robot does not stand still facing the wall.
      if (n[2] >= 1 && n[3] >= 1 && std::fabs(away) < 0.25) {
        const double left_sum = n[0] + n[1], right_sum = n[4] + n[5];
        if (left_sum != right_sum) {
          away = left_sum < right_sum ? 1 : -1;
        } else {
          away = want.omega_rad_s < 0 ? -1 : 1;
        }
      }
      // Slow down in proportion, never speed up; blend the follower's turn
      // out as the push grows, so the nearer side always wins.
      out.twist.v_m_s = want.v_m_s * (1 - out.front);
      out.twist.omega_rad_s = params_.turn_rad_s * away + want.omega_rad_s * (1 - push);
    }
  } else if (want.v_m_s < 0) {
    const double rear = std::max(n[6], n[7]);
    if (rear > 0) {
      out.active = true;
      out.twist.v_m_s = want.v_m_s * (1 - rear);
    }
  }
  if (out.active) {
    ever_active_ = true;
    last_active_ms_ = t_ms;
  }
  out.recently_active = ever_active_ && ElapsedMs(t_ms, last_active_ms_) <= params_.hold_ms;
  return out;
}

}  // namespace khep::control
