#include "khep/task/mission_context.hpp"

#include <utility>

namespace khep::task {

MissionContext::MissionContext(const MissionConfig& c)
    : config(c),
      planner(c.route),
      follower(c.follower),
      limiter(c.limits),
      ambient(c.food_sensing) {}

void MissionContext::SetMap(const mapping::MapImage& arena) {
  map = arena;
  planner.SetMap(View());
  control::CoverageGrid fresh = control::CoverageGrid::Like(View());
  if (coverage.width() > 0) fresh.CopySeenFrom(coverage);
  coverage = std::move(fresh);
}

control::Twist MissionContext::CommandedTwist() const {
  const control::WheelCommand last = limiter.last();
  return control::TwistFromWheels(last.left, last.right, config.drive);
}

void MissionContext::CountReplan(ReplanReason why) {
  ++counters.replans;
  switch (why) {
    case ReplanReason::kFoodCollected:
      ++counters.replans_food_collected;
      break;
    case ReplanReason::kDropOff:
      ++counters.replans_drop_off;
      break;
    case ReplanReason::kOffPath:
      ++counters.replans_off_path;
      break;
    case ReplanReason::kLowConfidence:
      ++counters.replans_low_confidence;
      break;
    case ReplanReason::kUnstuck:
      ++counters.replans_unstuck;
      break;
    default:
      break;
  }
  out.replanned = why;
}

void MissionContext::UseRoute(const Leg& next, const control::Route& route, ReplanReason why) {
  leg = next;
  leg.best_remaining_m = 1e9;
  leg.progress_ms = now_ms;
  follower.SetPath(route.points);
  ++path_version;
  CountReplan(why);
}

bool MissionContext::StartLeg(LegKind kind, Point2 goal, ReplanReason why, int site) {
  const auto route = planner.Plan(here(), goal, BudgetFor(kind));
  if (!route) {
    ++counters.route_failures;
    return false;
  }
  Leg next;
  next.kind = kind;
  next.goal = goal;
  next.site = site;
  next.start_ms = now_ms;
  UseRoute(next, *route, why);
  return true;
}

void MissionContext::ClearLeg() {
  leg = Leg{};
  follower.Clear();
}

void MissionContext::MarkCoverage() {
  // Marking coverage from a wrong pose would hide the very space not seen.
  if (config.coverage_needs_confidence && !in.estimate.confident) return;
  const Point2 p = here();
  if (covered_once && Distance_m(p, last_cover_at) < 0.01) return;
  const planning::OccupancyView view = View();
  coverage.MarkDisc(p, config.explore.sense_radius_m, &view, config.explore.frontier.classes);
  last_cover_at = p;
  covered_once = true;
}

}  // namespace khep::task
