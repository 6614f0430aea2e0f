#include "khep/task/round_order.hpp"

namespace khep::task {

RoundOrder PlanRoundOrder(const std::vector<double>& from_start, const std::vector<double>& to_end,
                          const planning::CostMatrix& between) {
  RoundOrder out;
  const size_t n = from_start.size();
  if (to_end.size() != n || between.size() != n) {
    out.cost = planning::kNoPath;
    return out;
  }
  for (const auto& row : between) {
    if (row.size() != n) {
      out.cost = planning::kNoPath;
      return out;
    }
  }
  if (n == 0) return out;
  planning::CostMatrix cost(n + 1, std::vector<double>(n + 1, 0));
  for (size_t i = 0; i < n; ++i) {
    cost[0][i + 1] = from_start[i];
    cost[i + 1][0] = to_end[i];
    for (size_t j = 0; j < n; ++j) {
      if (i != j) cost[i + 1][j + 1] = between[i][j];
    }
  }
  const planning::Tour tour = planning::OptimalTour(cost);
  for (int k : tour.order) out.order.push_back(k - 1);
  out.cost = tour.cost;
  out.exact = tour.exact;
  return out;
}

}  // namespace khep::task
