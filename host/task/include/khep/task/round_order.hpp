// The visiting order of one food round: an OPEN walk from where the robot
// is, through every site once, ending at the nest, of least total cost.
//
// planning::OptimalTour (Held-Karp, exact up to planning::kMaxExactSites)
// solves the closed tour from site 0 back to site 0 on a cost matrix that
// need not be symmetric. The open walk start -> sites -> end is exactly that
// closed tour on the matrix whose row 0 holds the costs from the start and
// whose column 0 holds the costs to the end: every closed tour 0 -> s1 ...
// sn -> 0 then costs start -> s1 ... sn -> end, and vice versa.
#pragma once

#include <vector>

#include "khep/planning/tour.hpp"

namespace khep::task {

struct RoundOrder {
  std::vector<int> order;  // indices into the sites, in visiting order
  double cost = 0;         // start -> order... -> end; planning::kNoPath if impossible
  bool exact = true;       // false beyond planning::kMaxExactSites sites
};

// from_start[i]: cost start -> site i; to_end[i]: site i -> end;
// between[i][j]: site i -> site j (n x n, diagonal ignored). All >= 0 or
// planning::kNoPath. Mismatched sizes give an empty order with cost kNoPath;
// no sites give an empty order with cost 0 (the caller adds start -> end).
RoundOrder PlanRoundOrder(const std::vector<double>& from_start, const std::vector<double>& to_end,
                          const planning::CostMatrix& between);

}  // namespace khep::task
