// Independent references for the planning tests: textbook Dijkstra over the
// same move rules (8-connected, a diagonal needs both side cells passable),
// written without the planner's tricks (std::priority_queue, no ring, no
// stamps), plus a path checker and a seeded random grid.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <vector>

#include "khep/planning/astar.hpp"
#include "khep/planning/costmap.hpp"

namespace khep::planning::testing {

inline bool Passable(const CostGrid& g, int x, int y) {
  return x >= 0 && y >= 0 && x < g.width() && y < g.height() && g.at(x, y) < kInflated;
}

// Is the move (x, y) -> (x + dx, y + dy) allowed?
inline bool MoveAllowed(const CostGrid& g, int x, int y, int dx, int dy) {
  if (!Passable(g, x + dx, y + dy)) return false;
  if (dx != 0 && dy != 0) return Passable(g, x + dx, y) && Passable(g, x, y + dy);
  return true;
}

// Integer move cost, the cost model as astar.hpp defines it.
inline uint64_t MoveCost(const CostGrid& g, int x, int y, int dx, int dy, bool cell_costs) {
  const uint64_t base = dx != 0 && dy != 0 ? kDiagonalCost : kStraightCost;
  const uint64_t c = cell_costs ? g.at(x + dx, y + dy) : 0;
  return base + ((base * c) >> kCostUnitShift);
}

// Exact distances from `from` to every cell (forward search) or from every
// cell to `from` (reverse = true), integer costs; UINT64_MAX where there is
// no path.
inline std::vector<uint64_t> DijkstraAll(const CostGrid& g, Cell from, bool cell_costs,
                                         bool reverse) {
  const int w = g.width(), h = g.height();
  std::vector<uint64_t> dist(static_cast<size_t>(w) * h, UINT64_MAX);
  using Item = std::pair<uint64_t, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
  dist[from.y * w + from.x] = 0;
  pq.push({0, from.y * w + from.x});
  while (!pq.empty()) {
    auto [d, i] = pq.top();
    pq.pop();
    if (d != dist[i]) continue;
    const int x = i % w, y = i / w;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        // Forward: move x,y -> x+dx,y+dy. Reverse: the move x+dx,y+dy -> x,y.
        uint64_t c;
        if (!reverse) {
          if (!MoveAllowed(g, x, y, dx, dy)) continue;
          c = MoveCost(g, x, y, dx, dy, cell_costs);
        } else {
          if (!Passable(g, x + dx, y + dy) || !MoveAllowed(g, x + dx, y + dy, -dx, -dy)) continue;
          c = MoveCost(g, x + dx, y + dy, -dx, -dy, cell_costs);
        }
        const int j = (y + dy) * w + x + dx;
        if (d + c < dist[j]) {
          dist[j] = d + c;
          pq.push({d + c, j});
        }
      }
    }
  }
  return dist;
}

// Shortest octile length in cells with real sqrt(2) (double Dijkstra), or
// -1 when unreachable. Independent of the planner's integer costs.
inline double DijkstraLength(const CostGrid& g, Cell s, Cell t) {
  const int w = g.width(), h = g.height();
  std::vector<double> dist(static_cast<size_t>(w) * h, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
  dist[s.y * w + s.x] = 0;
  pq.push({0, s.y * w + s.x});
  while (!pq.empty()) {
    auto [d, i] = pq.top();
    pq.pop();
    if (d != dist[i]) continue;
    const int x = i % w, y = i / w;
    if (x == t.x && y == t.y) return d;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if ((!dx && !dy) || !MoveAllowed(g, x, y, dx, dy)) continue;
        const double c = dx && dy ? std::sqrt(2.0) : 1.0;
        const int j = (y + dy) * w + x + dx;
        if (d + c < dist[j]) {
          dist[j] = d + c;
          pq.push({d + c, j});
        }
      }
    }
  }
  return -1;
}

// A path is valid when it runs start..goal by allowed moves and its cost and
// move counts are what the result says. Returns an empty string or the fault.
inline const char* PathFault(const CostGrid& g, const PlanResult& r, Cell s, Cell t,
                             bool cell_costs) {
  if (r.cells.empty()) return "empty path";
  if (r.cells.front() != s) return "does not start at the start";
  if (r.cells.back() != t) return "does not end at the goal";
  uint64_t cost = 0;
  int straight = 0, diagonal = 0;
  for (size_t i = 1; i < r.cells.size(); ++i) {
    const int dx = r.cells[i].x - r.cells[i - 1].x, dy = r.cells[i].y - r.cells[i - 1].y;
    if (std::abs(dx) > 1 || std::abs(dy) > 1 || (!dx && !dy)) return "not a neighbour move";
    if (!MoveAllowed(g, r.cells[i - 1].x, r.cells[i - 1].y, dx, dy)) {
      return "blocked cell or corner cut";
    }
    cost += MoveCost(g, r.cells[i - 1].x, r.cells[i - 1].y, dx, dy, cell_costs);
    (dx && dy ? diagonal : straight)++;
  }
  if (cost != r.cost) return "cost differs from the moves";
  if (straight != r.straight_moves || diagonal != r.diagonal_moves) return "move counts differ";
  return "";
}

// A w x h grid with each cell kLethal with probability p_blocked, else cost
// 0 or (with_costs) a random cost 0..kMaxCost.
// Built by Assign() (every level of the dead-end bits, as BuildCostmap's
// grids have; set() is covered by test_costmap).
inline CostGrid RandomGrid(std::mt19937& rng, int w, int h, double p_blocked, bool with_costs) {
  CostGrid g(w, h, 0.01);
  std::vector<uint8_t> values(static_cast<size_t>(w) * h, 0);
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int> cost(0, kMaxCost);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (u(rng) < p_blocked) {
        values[static_cast<size_t>(y) * w + x] = kLethal;
      } else if (with_costs && u(rng) < 0.5) {
        values[static_cast<size_t>(y) * w + x] = static_cast<uint8_t>(cost(rng));
      }
    }
  }
  g.Assign(values);
  return g;
}

}  // namespace khep::planning::testing
