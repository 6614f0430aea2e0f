// The end of a weight-1 search (private to khep::planning; jump_search.cpp
// and canonical_search.cpp).
#pragma once

#include <algorithm>
#include <cstdint>

#include "khep/planning/astar.hpp"

namespace khep::planning::internal {

// Finish a path the search wrote goal first into r->cells: put it start
// first, store the move counts, and check them against r->cost, which the
// search took from its keys, not from the path. 1 if they agree, -1 if not
// (a bug guard: Plan then falls back to the cell-by-cell search).
inline int FinishPath(int straight, int diagonal, PlanResult* r) {
  std::reverse(r->cells.begin(), r->cells.end());
  r->straight_moves = straight;
  r->diagonal_moves = diagonal;
  const uint64_t cost = static_cast<uint64_t>(straight) * kStraightCost +
                        static_cast<uint64_t>(diagonal) * kDiagonalCost;
  return cost == r->cost ? 1 : -1;
}

}  // namespace khep::planning::internal
