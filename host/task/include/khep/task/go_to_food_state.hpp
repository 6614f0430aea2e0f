// The go_to_food state: visit every known uncollected site in the order that
// minimises the round's path length, an exact Held-Karp tour
// (planning/tour.hpp) over A* route costs, open from the robot's position
// and ending at the nest (round_order.hpp). The order is rebuilt from
// wherever the robot is after every pick-up.
//
// Sites that cannot be reached from here, or from which the nest cannot, are
// left out of the round (counted as misses) rather than blocking it. On
// arrival the lamp must be seen (then it is homed onto), else the site
// counts a miss and is forgotten after max_misses in a row.
#pragma once

#include <optional>
#include <vector>

#include "khep/task/mission_context.hpp"

namespace khep::task {

class GoToFoodState {
 public:
  // Orders this round's visits from the robot's position; false when no
  // uncollected site is reachable.
  bool PlanTour(MissionContext& ctx);
  // Starts the leg to the next site of the tour that is still to collect
  // and has a route (each without one counts a miss); false when the tour
  // is used up.
  bool StartNextSite(MissionContext& ctx, ReplanReason why);
  // At the end of a site's leg: the site to home onto when its light is
  // seen, else nothing (the miss counted and the leg cleared).
  std::optional<int> Arrive(MissionContext& ctx);
  // A visit to site that found no food (or no way there): one more miss,
  // and the site is forgotten after max_misses.
  static void CountMiss(MissionContext& ctx, int site);

  void Remove(int site);
  void Clear() { tour_.clear(); }
  // The visiting order still ahead (site ids).
  const std::vector<int>& tour() const { return tour_; }

 private:
  std::vector<int> tour_;
};

}  // namespace khep::task
