#include "khep/task/go_to_food_state.hpp"

#include <algorithm>

#include "khep/planning/tour.hpp"
#include "khep/task/round_order.hpp"

namespace khep::task {

bool GoToFoodState::PlanTour(MissionContext& ctx) {
  std::vector<int> ids;
  for (const FoodSite& s : ctx.sites.all()) {
    if (!s.carried) ids.push_back(s.id);
  }
  const Point2 here = ctx.here(), nest = ctx.config.nest.centre;
  std::vector<int> reachable;
  std::vector<double> from_robot, to_nest;
  for (int id : ids) {
    const Point2 p = ctx.sites.Find(id)->position;
    const double a = ctx.planner.Cost(here, p), b = ctx.planner.Cost(p, nest);
    if (a == planning::kNoPath || b == planning::kNoPath) {
      ++ctx.counters.food_missed;
      continue;
    }
    reachable.push_back(id);
    from_robot.push_back(a);
    to_nest.push_back(b);
  }
  tour_.clear();
  if (reachable.empty()) return false;
  const size_t n = reachable.size();
  planning::CostMatrix between(n, std::vector<double>(n, 0));
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      if (i != j) {
        between[i][j] = ctx.planner.Cost(ctx.sites.Find(reachable[i])->position,
                                         ctx.sites.Find(reachable[j])->position);
      }
    }
  }
  const RoundOrder order = PlanRoundOrder(from_robot, to_nest, between);
  for (int k : order.order) tour_.push_back(reachable[static_cast<size_t>(k)]);
  return true;
}

bool GoToFoodState::StartNextSite(MissionContext& ctx, ReplanReason why) {
  while (!tour_.empty()) {
    const int id = tour_.front();
    tour_.erase(tour_.begin());
    const FoodSite* s = ctx.sites.Find(id);
    if (s == nullptr || s->carried) continue;
    if (ctx.StartLeg(LegKind::kSite, s->position, why, id)) return true;
    ++ctx.counters.food_missed;
  }
  return false;
}

std::optional<int> GoToFoodState::Arrive(MissionContext& ctx) {
  const FoodSite* site = ctx.sites.Find(ctx.leg.site);
  if (site != nullptr && ctx.ambient.light_near()) return site->id;
  CountMiss(ctx, ctx.leg.site);
  ctx.ClearLeg();
  return std::nullopt;
}

void GoToFoodState::CountMiss(MissionContext& ctx, int site) {
  ++ctx.counters.food_missed;
  if (FoodSite* s = ctx.sites.Find(site); s != nullptr && ++s->misses >= ctx.config.max_misses) {
    ctx.sites.Remove(s->id);
  }
}

void GoToFoodState::Remove(int site) {
  tour_.erase(std::remove(tour_.begin(), tour_.end(), site), tour_.end());
}

}  // namespace khep::task
