#include "khep/control/wall_follow.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace khep::control {

const char* ToString(WallPhase p) {
  switch (p) {
    case WallPhase::kSeek:
      return "seek";
    case WallPhase::kFollow:
      return "follow";
    case WallPhase::kCorner:
      return "corner";
    case WallPhase::kLost:
      return "lost";
  }
  return "?";
}

int WallFollower::NearerSide(const IrSignals& s) {
  return s[0] + s[1] + s[2] >= s[3] + s[4] + s[5] ? 1 : -1;
}

bool WallFollower::SeesWall(const IrSignals& s, int signal) {
  for (int i = 0; i < 6; ++i) {
    if (s[i] >= signal) return true;
  }
  return false;
}

void WallFollower::Start(int32_t left_pulses, int32_t right_pulses, int side) {
  left_ = left_pulses;
  right_ = right_pulses;
  side_ = side > 0 ? 1 : side < 0 ? -1 : 0;
  phase_ = side_ == 0 ? WallPhase::kSeek : WallPhase::kFollow;
  followed_m_ = seek_m_ = lost_m_ = since_lost_m_ = 0;
  was_lost_ = false;
}

double WallFollower::Travel(int32_t left_pulses, int32_t right_pulses) {
  const int32_t dl = PulseDelta(left_pulses, left_), dr = PulseDelta(right_pulses, right_);
  left_ = left_pulses;
  right_ = right_pulses;
  return 0.5 * (static_cast<double>(dl) + dr) * drive_.mm_per_pulse * 1e-3;
}

Twist WallFollower::Update(const IrSignals& s, int32_t left_pulses, int32_t right_pulses) {
  const WallFollowParams& p = params_;
  const double moved = Travel(left_pulses, right_pulses);
  const int front = std::max(s[2], s[3]);
  if (phase_ == WallPhase::kSeek) {
    seek_m_ += std::max(0.0, moved);
    if (!SeesWall(s, p.seen_signal)) return {p.seek_m_s, 0};
    side_ = NearerSide(s);
    phase_ = WallPhase::kFollow;
  } else {
    followed_m_ += std::fabs(moved);
  }
  const int m = side_ > 0 ? s[0] + s[1] : s[5] + s[4];
  const int diagonal = side_ > 0 ? s[1] : s[4];
  // Inner corner, a wall ahead and none beside (met head-on), or something
  // close ahead on the side (a corner met at an angle): turn in place away
  // from the side until the front and that diagonal are clear. Driving on
  // with an obstacle ahead of abeam would bring it to the blind flank.
  if (front >= p.corner_signal || diagonal >= p.diagonal_corner_signal ||
      (m < p.lost_signal && front >= p.seen_signal) ||
      (phase_ == WallPhase::kCorner &&
       (front >= p.corner_clear_signal || diagonal >= p.diagonal_clear_signal))) {
    phase_ = WallPhase::kCorner;
    return {0, -side_ * p.corner_turn_rad_s};
  }
  if (m < p.lost_signal) {
    // Outer corner: only straight moves (the front sensors watch those)
    // and turns in place (the body is round) near the corner; an arc would
    // sweep the flank behind the side sensor (no sensor between -68 and
    // 180 degrees) into the corner it is going round.
    // A glimpse of the wall during the manoeuvre (a turn sweeps the side
    // sensor over the wall's end) does not restart it.
    if (phase_ != WallPhase::kLost && (!was_lost_ || since_lost_m_ >= p.lost_straight_m)) {
      lost_stage_ = 0;
      lost_m_ = 0;
      lost_turns_ = 0;
    }
    phase_ = WallPhase::kLost;
    was_lost_ = true;
    since_lost_m_ = 0;
    const double turned =
        std::fabs(PulseDelta(right_pulses, turn_right0_) - PulseDelta(left_pulses, turn_left0_)) *
        drive_.mm_per_pulse * 1e-3 / drive_.wheel_base_m;
    if (lost_stage_ == 1 && turned >= p.lost_turn_rad) {
      lost_stage_ = 2;
      lost_m_ = 0;
    }
    if (lost_stage_ != 1) lost_m_ += std::max(0.0, moved);
    const double leg_m = lost_stage_ == 0 ? p.lost_straight_m : p.lost_after_turn_m;
    if (lost_stage_ != 1 && lost_m_ >= leg_m) {
      if (lost_turns_ >= p.lost_max_turns) {  // round and round: no wall there
        phase_ = WallPhase::kSeek;
        side_ = 0;
        return {p.seek_m_s, 0};
      }
      ++lost_turns_;
      lost_stage_ = 1;
      turn_left0_ = left_pulses;
      turn_right0_ = right_pulses;
    }
    if (lost_stage_ == 1) return {0, side_ * p.corner_turn_rad_s};
    return {p.follow_m_s, 0};
  }
  phase_ = WallPhase::kFollow;
  since_lost_m_ += std::fabs(moved);
  const double e = std::log(static_cast<double>(m) / p.target_signal);
  const double omega = std::clamp(-side_ * p.gain_rad_s * e, -p.omega_max_rad_s, p.omega_max_rad_s);
  // Slower while steering hard; too near (turning away at the limit): in
  // place, so the wall does not slide along the blind flank.
  const double hard = std::min(1.0, std::fabs(omega) / p.omega_max_rad_s);
  const double v = p.follow_m_s * (e > 0 ? 1 - hard : 1 - 0.5 * hard);
  return {v, omega};
}

}  // namespace khep::control
