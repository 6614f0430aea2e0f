// The exploring states, explore_first (until the first lamp) and explore
// (each round's search for new food): frontiers of the food-sensing
// coverage on the map (control/frontier.hpp), one leg per frontier.
//
// A leg ends when its goal's neighbourhood has been seen (its open area
// falls below leg_done_fraction of what it was when chosen), when the goal
// is reached, or after leg_timeout_ms (that goal is then blacklisted). A
// round explores at most round_explore_legs legs for at most
// round_explore_ms; then, or when no frontier is left, the round's tour
// comes next. Before the first food, a search with nothing left unseen
// clears the coverage and looks again (a lamp may have been passed while
// the estimate was off).
#pragma once

#include <cstdint>
#include <vector>

#include "khep/control/frontier.hpp"
#include "khep/task/mission_context.hpp"

namespace khep::task {

class ExploreState {
 public:
  enum class NextLeg : uint8_t {
    kStarted,    // a leg to a frontier is the current leg
    kRoundDone,  // this round's exploration is over: go for the food
    kNone,       // nothing reachable to explore now (retry after kRetryMs)
  };

  // A new round's exploration budget, from now_ms.
  void StartRound(uint32_t now_ms);
  // Chooses the next frontier and starts a leg to it. in_round: the state is
  // explore (a round's budget applies), not explore_first.
  NextLeg StartNextLeg(MissionContext& ctx, bool in_round, ReplanReason why);
  // Whether the current explore leg is over; if so it is counted and cleared.
  bool LegDone(MissionContext& ctx);
  // A goal not to be chosen again (until the coverage is cleared).
  void Blacklist(Point2 goal) { blacklist_.push_back(goal); }

  const std::vector<control::Frontier>& frontiers() const { return frontiers_; }

 private:
  int round_legs_ = 0;                        // legs explored this round
  uint32_t round_start_ms_ = 0;               // robot time the round's exploration began
  std::vector<control::Frontier> frontiers_;  // as last found
  std::vector<Point2> blacklist_;             // goals given up on
};

}  // namespace khep::task
