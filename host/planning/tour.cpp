#include "khep/planning/tour.hpp"

#include <algorithm>

namespace khep::planning {

double TourCost(const CostMatrix& cost, const std::vector<int>& order) {
  double total = 0;
  int at = 0;
  for (int s : order) {
    total += cost[at][s];
    at = s;
  }
  return total + cost[at][0];
}

namespace {

bool Square(const CostMatrix& cost) {
  for (const auto& row : cost) {
    if (row.size() != cost.size()) return false;
  }
  return true;
}

Tour HeldKarp(const CostMatrix& cost) {
  const int n = static_cast<int>(cost.size()) - 1;  // sites besides the nest
  const size_t subsets = size_t{1} << n;
  // best[S * n + j]: walk nest -> all of S -> site j + 1 (j's bit is in S).
  std::vector<double> best(subsets * n, kNoPath);
  std::vector<signed char> prev(subsets * n, -1);
  for (int j = 0; j < n; ++j) best[(size_t{1} << j) * n + j] = cost[0][j + 1];
  for (size_t s = 1; s < subsets; ++s) {
    for (int j = 0; j < n; ++j) {
      if (!(s >> j & 1)) continue;
      const double here = best[s * n + j];
      if (here == kNoPath) continue;
      for (int k = 0; k < n; ++k) {
        if (s >> k & 1) continue;
        const size_t t = s | size_t{1} << k;
        const double c = here + cost[j + 1][k + 1];
        if (c < best[t * n + k]) {
          best[t * n + k] = c;
          prev[t * n + k] = static_cast<signed char>(j);
        }
      }
    }
  }
  Tour tour;
  tour.cost = kNoPath;
  const size_t all = subsets - 1;
  int last = -1;
  for (int j = 0; j < n; ++j) {
    const double c = best[all * n + j] + cost[j + 1][0];
    if (c < tour.cost) {
      tour.cost = c;
      last = j;
    }
  }
  if (last < 0) {  // no finite tour: report the identity order
    for (int j = 1; j <= n; ++j) tour.order.push_back(j);
    return tour;
  }
  for (size_t s = all; last >= 0;) {
    tour.order.push_back(last + 1);
    const int p = prev[s * n + last];
    s &= ~(size_t{1} << last);
    last = p;
  }
  std::reverse(tour.order.begin(), tour.order.end());
  return tour;
}

// Nearest neighbour, then 2-opt until no reversal helps (Croes 1958). For
// asymmetric costs the reversal is evaluated in full.
Tour Heuristic(const CostMatrix& cost) {
  const int n = static_cast<int>(cost.size()) - 1;
  std::vector<bool> used(n + 1, false);
  Tour tour;
  tour.exact = false;
  int at = 0;
  for (int step = 0; step < n; ++step) {
    int pick = -1;
    for (int s = 1; s <= n; ++s) {
      if (!used[s] && (pick < 0 || cost[at][s] < cost[at][pick])) pick = s;
    }
    used[pick] = true;
    tour.order.push_back(pick);
    at = pick;
  }
  tour.cost = TourCost(cost, tour.order);
  for (bool improved = true; improved;) {
    improved = false;
    for (int i = 0; i + 1 < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        std::vector<int> cand = tour.order;
        std::reverse(cand.begin() + i, cand.begin() + j + 1);
        const double c = TourCost(cost, cand);
        if (c < tour.cost) {
          tour.order = std::move(cand);
          tour.cost = c;
          improved = true;
        }
      }
    }
  }
  return tour;
}

}  // namespace

Tour OptimalTour(const CostMatrix& cost) {
  if (cost.size() <= 1 || !Square(cost)) return Tour{};
  const int n = static_cast<int>(cost.size()) - 1;
  return n <= kMaxExactSites ? HeldKarp(cost) : Heuristic(cost);
}

CostMatrix PathCostMatrix(AStar& planner, const CostGrid& grid, const std::vector<Cell>& sites,
                          const AStarOptions& options) {
  const size_t n = sites.size();
  CostMatrix m(n, std::vector<double>(n, kNoPath));
  const double to_m = grid.resolution_m() / static_cast<double>(kStraightCost);
  for (size_t i = 0; i < n; ++i) {
    m[i][i] = 0;
    for (size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const PlanResult r = planner.Plan(grid, sites[i], sites[j], options);
      if (r.ok()) m[i][j] = static_cast<double>(r.cost) * to_m;
    }
  }
  return m;
}

}  // namespace khep::planning
