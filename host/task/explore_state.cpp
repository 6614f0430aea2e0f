#include "khep/task/explore_state.hpp"

namespace khep::task {

void ExploreState::StartRound(uint32_t now_ms) {
  round_legs_ = 0;
  round_start_ms_ = now_ms;
}

ExploreState::NextLeg ExploreState::StartNextLeg(MissionContext& ctx, bool in_round,
                                                 ReplanReason why) {
  const MissionConfig& config = ctx.config;
  if (in_round && (round_legs_ >= config.round_explore_legs ||
                   ctx.Elapsed(round_start_ms_) >= config.round_explore_ms)) {
    return NextLeg::kRoundDone;
  }
  const planning::OccupancyView view = ctx.View();
  for (int attempt = 0; attempt < 2; ++attempt) {
    frontiers_ = control::FindFrontiers(view, &ctx.coverage, config.explore.frontier);
    auto target = control::ChooseFrontier(frontiers_, view, ctx.coverage, ctx.planner, ctx.pose,
                                          config.explore, blacklist_);
    if (target) {
      Leg leg;
      leg.kind = LegKind::kExplore;
      leg.goal = target->goal;
      leg.gain_m2 = target->gain_m2;
      leg.start_ms = ctx.now_ms;
      ctx.UseRoute(leg, target->route, why);
      return NextLeg::kStarted;
    }
    if (in_round) return NextLeg::kRoundDone;
    // Searching for the first food and nothing left unseen: look again (a
    // lamp may have been passed while the estimate was off).
    if (attempt == 0 && (ctx.coverage.seen_count() > 0 || !blacklist_.empty())) {
      ctx.coverage.Clear();
      blacklist_.clear();
      ctx.covered_once = false;
      ++ctx.counters.coverage_resets;
      ctx.MarkCoverage();
    }
  }
  ctx.retry_ms = ctx.now_ms + kRetryMs;
  return NextLeg::kNone;
}

bool ExploreState::LegDone(MissionContext& ctx) {
  const MissionConfig& config = ctx.config;
  // A leg ends when its goal's neighbourhood has been seen, not when the
  // goal is reached: the next frontier is chosen while still moving.
  const bool timed_out = ctx.Elapsed(ctx.leg.start_ms) >= config.leg_timeout_ms;
  const double open =
      control::OpenArea_m2(ctx.View(), &ctx.coverage, ctx.leg.goal, config.explore.sense_radius_m,
                           config.explore.frontier.classes);
  const bool seen = open < config.leg_done_fraction * ctx.leg.gain_m2;
  if (!ctx.follower.arrived() && !timed_out && !seen) return false;
  ++ctx.counters.explore_legs;
  ++round_legs_;
  if (timed_out || (!seen && config.blacklist_arrived_unseen)) blacklist_.push_back(ctx.leg.goal);
  ctx.ClearLeg();
  return true;
}

}  // namespace khep::task
