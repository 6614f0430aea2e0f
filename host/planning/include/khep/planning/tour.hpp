// Visit order for the food round: start at the nest, visit every known food
// source once, return to the nest, minimising the total path cost.
//
// Exact by the Held-Karp dynamic programme (Bellman, JACM 9(1), 1962; Held
// and Karp, J. SIAM 10(1), 1962): best[S][j] = cheapest walk from the nest
// through exactly the sites in S ending at j, over all subsets S, in
// O(2^n n^2) time and O(2^n n) memory. Exact up to kMaxExactSites sites
// (the mission needs 8: 256 x 8 states); beyond that a nearest-neighbour
// tour improved by 2-opt is returned and marked inexact.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "khep/planning/astar.hpp"
#include "khep/planning/costmap.hpp"

namespace khep::planning {

constexpr int kMaxExactSites = 16;
constexpr double kNoPath = std::numeric_limits<double>::infinity();

// A square matrix: cost[i][j] from site i to site j, >= 0, kNoPath when
// there is no path. Site 0 is the nest. It need not be symmetric.
using CostMatrix = std::vector<std::vector<double>>;

struct Tour {
  std::vector<int> order;  // the sites 1..n in visiting order (nest omitted)
  double cost = 0;         // nest -> order... -> nest; kNoPath if impossible
  bool exact = true;       // false when the heuristic was used
};

// The cheapest closed tour from site 0 through all other sites. An empty or
// non-square matrix gives an empty order with cost 0. Ties go to the order
// that is lexicographically smallest in the DP's scan (deterministic).
Tour OptimalTour(const CostMatrix& cost);

// Tour cost of a given visiting order (nest at both ends).
double TourCost(const CostMatrix& cost, const std::vector<int>& order);

// Pairwise A* costs between sites (cells of grid), in metres of cost-weighted
// length: PlanResult::cost / kStraightCost * resolution. Unreachable pairs
// and blocked sites give kNoPath; the diagonal is 0. n (n - 1) queries.
CostMatrix PathCostMatrix(AStar& planner, const CostGrid& grid, const std::vector<Cell>& sites,
                          const AStarOptions& options = {});

}  // namespace khep::planning
