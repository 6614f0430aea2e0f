#include "khep/task/unstuck_state.hpp"

namespace khep::task {

UnstuckState::UnstuckState(const MissionConfig& config) : unstuck_(config.unstuck, config.drive) {}

// Turn away from the side the IR says is more crowded.
void UnstuckState::Start(MissionContext& ctx, State resume) {
  resume_ = resume;
  const control::IrSignals& s = ctx.in.ir_signal;
  const int left = s[0] + s[1] + s[2], right = s[3] + s[4] + s[5];
  unstuck_.Start(ctx.now_ms, ctx.in.left_pulses, ctx.in.right_pulses, left > right ? -1 : 1);
  ++ctx.counters.unstuck;
  ++ctx.leg.unstucks;
}

UnstuckState::Step UnstuckState::Update(MissionContext& ctx) {
  const control::IrSignals& s = ctx.in.ir_signal;
  const auto& stop = ctx.config.avoidance.stop;
  const bool rear_blocked = s[6] >= stop[6] || s[7] >= stop[7];
  const control::Twist t =
      unstuck_.Update(ctx.now_ms, ctx.in.left_pulses, ctx.in.right_pulses, rear_blocked);
  if (unstuck_.phase() != control::UnstuckPhase::kDone) return {t, false, false};
  unstuck_.Clear();
  const bool abandon =
      ctx.leg.unstucks >= ctx.config.max_leg_unstucks && resume_ != State::kRelocalise;
  return {{}, true, abandon};
}

}  // namespace khep::task
