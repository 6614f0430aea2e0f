#include "khep/task/relocalise_state.hpp"

#include <cmath>

namespace khep::task {

namespace {
constexpr double kPi = 3.14159265358979323846;

const char* PhaseName(int p) {
  static const char* const kNames[] = {"walls", "turn_away", "split_turn", "split_drive"};
  return kNames[p];
}
}  // namespace

RelocaliseState::RelocaliseState(const MissionConfig& config)
    : wall_(config.wall_follow, config.drive) {}

void RelocaliseState::Start(MissionContext& ctx, State resume) {
  resume_ = resume;
  saved_leg_ = ctx.leg;
  ctx.ClearLeg();
  ++ctx.counters.relocalisations;
  attempts_ = 0;
  splits_ = 0;
  follow_then_plan_ = false;
  status_ = RelocaliseStatus{};
}

void RelocaliseState::SetPhase(Phase p) {
  phase_ = p;
  status_.phase = PhaseName(static_cast<int>(p));
}

int RelocaliseState::ModesNow(const MissionContext& ctx) const {
  return ctx.in.hypotheses.CountAtLeast(ctx.config.split.min_share_q16);
}

void RelocaliseState::StartBout(MissionContext& ctx) {
  const control::IrSignals& s = ctx.in.ir_signal;
  const bool sees = control::WallFollower::SeesWall(s, ctx.config.wall_follow.seen_signal);
  wall_.Start(ctx.in.left_pulses, ctx.in.right_pulses,
              sees ? control::WallFollower::NearerSide(s) : 0);
  SetPhase(Phase::kWalls);
  phase_start_ms_ = ctx.now_ms;
  status_.modes = ModesNow(ctx);
  TryPlan(ctx);
}

bool RelocaliseState::TryPlan(MissionContext& ctx) {
  const int modes = ModesNow(ctx);
  eval_modes_ = modes;
  differs_ = false;
  if (beam_map_ == nullptr || sensors_.empty() || modes < 2 ||
      splits_ >= ctx.config.relocalise_split_max) {
    return false;
  }
  const localisation::SplitMotion plan =
      localisation::ChooseSplitMotion(ctx.in.hypotheses, *beam_map_, sensors_, ctx.config.split);
  ++ctx.counters.relocalise_plans;
  status_.planned = true;
  status_.plan_modes = plan.modes;
  status_.split = plan.found;
  status_.turn_mdeg = plan.turn_mdeg;
  status_.split_q8 = plan.split_q8;
  status_.length_um = plan.length_um;
  status_.unsplittable = plan.unsplittable;
  if (!plan.found) {
    ++ctx.counters.relocalise_unsplittable;
    return false;
  }
  ++splits_;
  ++ctx.counters.relocalise_split_motions;
  StartTurn(ctx, plan.turn_mdeg * kPi / 180000.0, Phase::kSplitTurn);
  return true;
}

void RelocaliseState::StartTurn(MissionContext& ctx, double turn_rad, Phase phase) {
  SetPhase(phase);
  turn_sign_ = turn_rad < 0 ? -1 : 1;
  turn_rad_ = std::fabs(turn_rad);
  turn_left0_ = ctx.in.left_pulses;
  turn_right0_ = ctx.in.right_pulses;
  phase_start_ms_ = ctx.now_ms;
}

bool RelocaliseState::TurnDone(const MissionContext& ctx) const {
  const MissionConfig& config = ctx.config;
  const Inputs& in = ctx.in;
  const double dl =
      control::PulseDelta(in.left_pulses, turn_left0_) * config.drive.mm_per_pulse * 1e-3;
  const double dr =
      control::PulseDelta(in.right_pulses, turn_right0_) * config.drive.mm_per_pulse * 1e-3;
  const double turned = std::fabs(dr - dl) / config.drive.wheel_base_m;
  const double rate = config.relocalise_turn_rad_s;
  const uint32_t timeout_ms = static_cast<uint32_t>(2 * turn_rad_ / rate * 1000);
  return !(turned < turn_rad_ && ctx.Elapsed(phase_start_ms_) < timeout_ms);
}

RelocaliseState::Step RelocaliseState::Update(MissionContext& ctx, const EstimateTrust& trust) {
  const MissionConfig& config = ctx.config;
  const Inputs& in = ctx.in;
  status_.planned = false;
  status_.modes = ModesNow(ctx);
  if (trust.Regained(config, ctx.now_ms)) {
    ctx.ClearLeg();
    ctx.leg = saved_leg_;
    return {{}, true};
  }
  // A count that differs from the evaluated one for relocalise_replan_ms
  // (a weak mode flickering about the share threshold does not).
  if (status_.modes == eval_modes_) {
    differs_ = false;
  } else if (!differs_) {
    differs_ = true;
    differs_ms_ = ctx.now_ms;
  }
  const bool modes_changed = differs_ && ctx.Elapsed(differs_ms_) >= config.relocalise_replan_ms;
  if (phase_ == Phase::kSplitDrive) {
    const bool at_wall = wall_.phase() != control::WallPhase::kSeek;
    const bool ended = wall_.seek_m() * 1e6 >= config.split.max_drive_um ||
                       ctx.Elapsed(phase_start_ms_) >= config.relocalise_bout_ms;
    if (at_wall || ((ended || modes_changed) && !TryPlan(ctx))) {
      // Along the wall found (or on toward one): the recipe's bout, whose
      // readings test the modes the drive was chosen to split.
      SetPhase(Phase::kWalls);
      phase_start_ms_ = ctx.now_ms;
      follow_then_plan_ = at_wall;
    }
  } else if (phase_ == Phase::kWalls) {
    const bool followed =
        follow_then_plan_ && wall_.followed_m() >= config.relocalise_split_follow_m;
    if (followed) follow_then_plan_ = false;
    // A split motion instead of the rest of this bout, or the bout goes on.
    if (modes_changed || followed) TryPlan(ctx);
  }
  if (phase_ == Phase::kSplitTurn) {
    if (!TurnDone(ctx)) return {{0, turn_sign_ * config.relocalise_turn_rad_s}, false};
    wall_.Start(in.left_pulses, in.right_pulses, 0);  // straight on to the first wall
    SetPhase(Phase::kSplitDrive);
    phase_start_ms_ = ctx.now_ms;
  }
  if (phase_ == Phase::kSplitDrive) {
    return {wall_.Update(in.ir_signal, in.left_pulses, in.right_pulses), false};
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
    StartTurn(ctx, (wall_.side() > 0 ? -1 : 1) * config.relocalise_turn_rad,
              Phase::kTurnAway);  // away from the wall followed
  }
  if (!TurnDone(ctx)) return {{0, turn_sign_ * config.relocalise_turn_rad_s}, false};
  wall_.Start(in.left_pulses, in.right_pulses, 0);  // straight on to another wall
  SetPhase(Phase::kWalls);
  phase_start_ms_ = ctx.now_ms;
  return {wall_.Update(in.ir_signal, in.left_pulses, in.right_pulses), false};
}

}  // namespace khep::task
