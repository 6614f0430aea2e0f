#include "khep/task/relocalise_state.hpp"

#include <cmath>

namespace khep::task {

RelocaliseState::RelocaliseState(const MissionConfig& config)
    : wall_(config.wall_follow, config.drive) {}

void RelocaliseState::Start(MissionContext& ctx, State resume) {
  resume_ = resume;
  saved_leg_ = ctx.leg;
  ctx.ClearLeg();
  ++ctx.counters.relocalisations;
  attempts_ = 0;
}

void RelocaliseState::StartBout(MissionContext& ctx) {
  const control::IrSignals& s = ctx.in.ir_signal;
  const bool sees = control::WallFollower::SeesWall(s, ctx.config.wall_follow.seen_signal);
  wall_.Start(ctx.in.left_pulses, ctx.in.right_pulses,
              sees ? control::WallFollower::NearerSide(s) : 0);
  phase_ = Phase::kWalls;
  phase_start_ms_ = ctx.now_ms;
}

RelocaliseState::Step RelocaliseState::Update(MissionContext& ctx, const EstimateTrust& trust) {
  const MissionConfig& config = ctx.config;
  const Inputs& in = ctx.in;
  if (trust.Regained(config, ctx.now_ms)) {
    ctx.ClearLeg();
    ctx.leg = saved_leg_;
    return {{}, true};
  }
  if (phase_ == Phase::kWalls) {
    if (!wall_.done() && ctx.Elapsed(phase_start_ms_) < config.relocalise_bout_ms) {
      return {wall_.Update(in.ir_signal, in.left_pulses, in.right_pulses), false};
    }
    // Still lost after that much wall: give up, or try another wall.
    if (++attempts_ >= config.relocalise_attempts) {
      ++ctx.counters.relocalise_failures;
      ctx.ClearLeg();
      ctx.leg = saved_leg_;
      return {{}, true};
    }
    phase_ = Phase::kTurnAway;
    turn_sign_ = wall_.side() > 0 ? -1 : 1;  // away from the wall followed
    turn_left0_ = in.left_pulses;
    turn_right0_ = in.right_pulses;
    phase_start_ms_ = ctx.now_ms;
  }
  const double dl =
      control::PulseDelta(in.left_pulses, turn_left0_) * config.drive.mm_per_pulse * 1e-3;
  const double dr =
      control::PulseDelta(in.right_pulses, turn_right0_) * config.drive.mm_per_pulse * 1e-3;
  const double turned = std::fabs(dr - dl) / config.drive.wheel_base_m;
  const double rate = config.relocalise_turn_rad_s;
  const uint32_t timeout_ms = static_cast<uint32_t>(2 * config.relocalise_turn_rad / rate * 1000);
  if (turned < config.relocalise_turn_rad && ctx.Elapsed(phase_start_ms_) < timeout_ms) {
    return {{0, turn_sign_ * rate}, false};
  }
  wall_.Start(in.left_pulses, in.right_pulses, 0);  // straight on to another wall
  phase_ = Phase::kWalls;
  phase_start_ms_ = ctx.now_ms;
  return {wall_.Update(in.ir_signal, in.left_pulses, in.right_pulses), false};
}

}  // namespace khep::task
