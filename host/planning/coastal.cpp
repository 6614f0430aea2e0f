#include "khep/planning/coastal.hpp"

#include <algorithm>
#include <cmath>
#include <queue>
#include <utility>

namespace khep::planning {

namespace {

// Directions in angular order, so a turn is the index difference (x 45 deg).
constexpr int kRingDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kRingDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};
constexpr int kNoDir = 8;
// At most this many (cell, bucket) states, 24 bytes each (about 200 MB):
// a 1000 x 500 grid with 16 buckets.
constexpr size_t kMaxStates = size_t{1} << 23;

int Turn45(int from, int to) {
  if (from == kNoDir) return 0;
  const int d = std::abs(from - to) % 8;
  return std::min(d, 8 - d);
}

int DirOf(Cell a, Cell b) {
  for (int d = 0; d < 8; ++d)
    if (b.x - a.x == kRingDx[d] && b.y - a.y == kRingDy[d]) return d;
  return kNoDir;
}

constexpr double kPi = 3.14159265358979323846;

}  // namespace

void CoastalPlanner::SetLayer(const CostGrid& grid, const SightLayer& layer,
                              const CoastalParams& params) {
  p_ = params;
  sight_.clear();
  width_ = grid.width();
  height_ = grid.height();
  stride_ = grid.stride();
  resolution_m_ = grid.resolution_m();
  if (width_ <= 0 || layer.empty() || layer.resolution_m <= 0) return;
  sight_.assign(grid.padded_size(), static_cast<uint8_t>(Sight::kOpen));
  for (int iy = 0; iy < height_; ++iy) {
    for (int ix = 0; ix < width_; ++ix) {
      const Point2 c = grid.CellToWorld({ix, iy});
      const double fx = std::floor((c.x_m - layer.origin_x_m) / layer.resolution_m);
      const double fy = std::floor((c.y_m - layer.origin_y_m) / layer.resolution_m);
      if (fx < 0 || fy < 0 || fx >= layer.width || fy >= layer.height) continue;
      const size_t i =
          static_cast<size_t>(fy) * static_cast<size_t>(layer.width) + static_cast<size_t>(fx);
      Sight s = Sight::kOpen;
      if (layer.weak_sd_m[i] <= p_.pin_sd_m)
        s = Sight::kPinned;
      else if (layer.strong_sd_m[i] <= p_.wall_sd_m)
        s = Sight::kWall;
      sight_[static_cast<size_t>(grid.Index(ix, iy))] = static_cast<uint8_t>(s);
    }
  }
}

Sight CoastalPlanner::SightAt(Cell c) const {
  if (sight_.empty() || c.x < 0 || c.y < 0 || c.x >= width_ || c.y >= height_) return Sight::kOpen;
  return static_cast<Sight>(sight_[static_cast<size_t>((c.y + 1) * stride_ + c.x + 1)]);
}

double CoastalPlanner::SdAfter_m(double d) const {
  const double h0 = p_.heading_sd0_rad * d;
  const double v = p_.start_sd_m * p_.start_sd_m + p_.trans_var_m2_per_m * d + h0 * h0 +
                   p_.heading_var_rad2_per_m * d * d * d / 3.0;
  return std::sqrt(std::max(0.0, v));
}

double CoastalPlanner::MaxOpen_m(double budget_m) const {
  if (SdAfter_m(0) > budget_m) return 0;
  double lo = 0, hi = 1;
  while (SdAfter_m(hi) <= budget_m && hi < 1e4) hi *= 2;
  for (int i = 0; i < 60; ++i) {  // sd(d) grows with d: bisect
    const double mid = 0.5 * (lo + hi);
    (SdAfter_m(mid) <= budget_m ? lo : hi) = mid;
  }
  return lo;
}

double CoastalPlanner::Step(double open_m, Sight s, double len_m, int turn_45) const {
  if (s == Sight::kPinned) return 0;
  if (s == Sight::kWall) return open_m;
  double extra = 0;
  if (turn_45 >= 2 && p_.heading_var_rad2_per_m > 0)
    extra = p_.heading_var_rad2_per_rad * turn_45 * (kPi / 4) / p_.heading_var_rad2_per_m;
  return open_m + len_m + extra;
}

double CoastalPlanner::PeakSd_m(const std::vector<Cell>& cells, double open_m) const {
  double d = open_m, peak = SdAfter_m(d);
  int dir = kNoDir;
  for (size_t i = 1; i < cells.size(); ++i) {
    const int nd = DirOf(cells[i - 1], cells[i]);
    const double len = (nd % 2 ? std::sqrt(2.0) : 1.0) * resolution_m_;
    d = Step(d, SightAt(cells[i]), len, Turn45(dir, nd));
    dir = nd;
    peak = std::max(peak, SdAfter_m(d));
  }
  return peak;
}

PlanResult CoastalPlanner::Plan(const CostGrid& grid, Cell start, Cell goal, double budget_m,
                                bool use_cell_costs, double start_open_m) {
  PlanResult r;
  r.method = SearchMethod::kCoastal;
  if (grid.width() > kMaxGridSide || grid.height() > kMaxGridSide ||
      static_cast<long>(grid.width()) * grid.height() > kMaxGridCells) {
    r.status = PlanStatus::kGridTooLarge;
    return r;
  }
  if (!grid.Contains(start)) {
    r.status = PlanStatus::kStartOutside;
    return r;
  }
  if (!grid.Contains(goal)) {
    r.status = PlanStatus::kGoalOutside;
    return r;
  }
  if (grid.Blocked(start)) {
    r.status = PlanStatus::kStartBlocked;
    return r;
  }
  if (grid.Blocked(goal)) {
    r.status = PlanStatus::kGoalBlocked;
    return r;
  }
  r.status = PlanStatus::kUnreachable;
  if (!ready() || grid.width() != width_ || grid.height() != height_) return r;
  const double max_open = MaxOpen_m(budget_m);
  if (SdAfter_m(start_open_m) > budget_m && SightAt(start) != Sight::kPinned) return r;
  const int buckets = std::clamp(p_.buckets, 1, 256);
  const int per_cell = buckets + 1;
  const double bucket_m = max_open > 0 ? max_open / buckets : 1;
  auto bucket_of = [&](double d) {
    return std::min(buckets, static_cast<int>(std::ceil(d / bucket_m - 1e-9)));
  };
  const size_t states = grid.padded_size() * static_cast<size_t>(per_cell);
  if (states > kMaxStates) {  // memory stays bounded whatever the map
    r.status = PlanStatus::kGridTooLarge;
    return r;
  }
  if (nodes_.size() != states) {
    nodes_.assign(states, Node{0, 0, 0, 0, kNoDir});
    generation_ = 0;
  }
  if (generation_ >= (1u << 30)) {
    std::fill(nodes_.begin(), nodes_.end(), Node{0, 0, 0, 0, kNoDir});
    generation_ = 0;
  }
  ++generation_;
  const uint32_t open = 2 * generation_, closed = open + 1;
  const uint8_t* cells = grid.padded();
  const int stride = grid.stride();
  uint64_t step[2][256];
  for (int v = 0; v < 256; ++v) {
    const uint64_t c = use_cell_costs ? static_cast<uint64_t>(v) : 0;
    step[0][v] = kStraightCost + ((kStraightCost * c) >> kCostUnitShift);
    step[1][v] = kDiagonalCost + ((kDiagonalCost * c) >> kCostUnitShift);
  }
  const double weight = budget_m > 0 ? std::max(0.0, p_.uncertainty_weight) / budget_m : 0;
  // The uncertainty cost of a move into bucket b, from the spread at the
  // bucket's upper edge (no square root per move).
  uint64_t extra_cost[2][257];
  for (int b = 0; b <= buckets; ++b) {
    const double sd = b == 0 ? 0 : SdAfter_m(std::min(max_open, b * bucket_m));
    extra_cost[0][b] = static_cast<uint64_t>(static_cast<double>(kStraightCost) * weight * sd);
    extra_cost[1][b] = static_cast<uint64_t>(static_cast<double>(kDiagonalCost) * weight * sd);
  }
  // Per cell, the lowest bucket expanded there so far: a label popped
  // later has a g at least as large (A* order), so it is worth expanding
  // only with a smaller open stretch.
  if (best_stamp_.size() != grid.padded_size()) {
    best_stamp_.assign(grid.padded_size(), 0);
    best_bucket_.assign(grid.padded_size(), 0);
  }
  auto dominated = [&](uint32_t cell, int b) {
    return best_stamp_[cell] == generation_ && b >= best_bucket_[cell];
  };

  using Entry = std::pair<uint64_t, uint32_t>;  // f, state
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  const double d0 = SightAt(start) == Sight::kPinned ? 0 : start_open_m;
  const uint32_t s0 = static_cast<uint32_t>(grid.Index(start.x, start.y) * per_cell +
                                            bucket_of(std::min(d0, max_open)));
  nodes_[s0] = Node{0, static_cast<float>(d0), s0, open, kNoDir};
  queue.push({OctileDistance(start, goal), s0});
  const uint32_t goal_index = static_cast<uint32_t>(grid.Index(goal.x, goal.y));
  uint32_t found = UINT32_MAX;
  while (!queue.empty()) {
    const Entry e = queue.top();
    queue.pop();
    Node& cur = nodes_[e.second];
    if (cur.stamp == closed) continue;
    cur.stamp = closed;
    const uint32_t ci = e.second / static_cast<uint32_t>(per_cell);
    const int cb = static_cast<int>(e.second % static_cast<uint32_t>(per_cell));
    if (dominated(ci, cb)) continue;
    best_stamp_[ci] = generation_;
    best_bucket_[ci] = static_cast<uint16_t>(cb);
    ++r.expanded;
    if (ci == goal_index) {
      found = e.second;
      break;
    }
    const int cx = static_cast<int>(ci % static_cast<uint32_t>(stride)) - 1;
    const int cy = static_cast<int>(ci / static_cast<uint32_t>(stride)) - 1;
    for (int d = 0; d < 8; ++d) {
      const int nx = cx + kRingDx[d], ny = cy + kRingDy[d];
      const uint32_t ni = static_cast<uint32_t>(grid.Index(nx, ny));
      const uint8_t v = cells[ni];
      if (v >= kInflated) continue;
      const bool diagonal = d % 2 == 1;
      if (diagonal &&
          (cells[grid.Index(nx, cy)] >= kInflated || cells[grid.Index(cx, ny)] >= kInflated))
        continue;  // no corner cutting
      const double len = (diagonal ? std::sqrt(2.0) : 1.0) * resolution_m_;
      const double nd = Step(cur.open_m, static_cast<Sight>(sight_[ni]), len, Turn45(cur.dir, d));
      if (nd > max_open) continue;  // beyond the budget: refused
      const int nb = bucket_of(nd);
      if (dominated(ni, nb)) continue;
      const uint32_t ns = ni * static_cast<uint32_t>(per_cell) + static_cast<uint32_t>(nb);
      Node& n = nodes_[ns];
      const uint64_t ng = cur.g + step[diagonal][v] + extra_cost[diagonal][nb];
      if (n.stamp == closed || (n.stamp == open && n.g <= ng)) continue;
      n = Node{ng, static_cast<float>(nd), e.second, open, static_cast<uint8_t>(d)};
      queue.push({ng + OctileDistance({nx, ny}, goal), ns});
      ++r.pushed;
    }
  }
  if (found == UINT32_MAX) return r;
  r.status = PlanStatus::kOk;
  r.cost = nodes_[found].g;
  for (uint32_t s = found;; s = nodes_[s].parent) {
    const uint32_t ci = s / static_cast<uint32_t>(per_cell);
    r.cells.push_back({static_cast<int>(ci % static_cast<uint32_t>(stride)) - 1,
                       static_cast<int>(ci / static_cast<uint32_t>(stride)) - 1});
    if (nodes_[s].dir != kNoDir) (nodes_[s].dir % 2 ? r.diagonal_moves : r.straight_moves)++;
    if (s == s0) break;
  }
  std::reverse(r.cells.begin(), r.cells.end());
  return r;
}

}  // namespace khep::planning
