#include "khep/planning/astar.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "khep/planning/internal/jump.hpp"

namespace khep::planning {

namespace {

// Directions 0-3 straight (E, W, N, S), 4-7 diagonal (NE, NW, SE, SW).
using internal::kDirDx;
using internal::kDirDy;
// The two straight directions a diagonal passes between.
constexpr int kSideX[8] = {0, 0, 0, 0, 0, 1, 0, 1};  // E or W
constexpr int kSideY[8] = {0, 0, 0, 0, 2, 2, 3, 3};  // N or S

// Direction index of a unit step (dx, dy), dx, dy in -1..1, not both 0.
constexpr int kDirOf[9] = {7, 3, 6, 1, -1, 0, 5, 2, 4};  // [(dy + 1) * 3 + dx + 1]
inline int Direction(int dx, int dy) { return kDirOf[(dy + 1) * 3 + dx + 1]; }

// Node word layout (astar.hpp).
constexpr uint64_t kGMask = (uint64_t{1} << 48) - 1;
constexpr uint32_t kMaxGeneration = (1u << 12) - 1;  // stamps are 13 bits
inline uint64_t NodeG(uint64_t n) { return n & kGMask; }
inline int NodeDir(uint64_t n) { return static_cast<int>(n >> 48 & 7); }
inline uint32_t NodeStamp(uint64_t n) { return static_cast<uint32_t>(n >> 51); }
inline uint64_t MakeNode(uint64_t g, int dir, uint32_t stamp) {
  return g | static_cast<uint64_t>(dir) << 48 | static_cast<uint64_t>(stamp) << 51;
}

uint32_t Pack(int x, int y) { return static_cast<uint32_t>(x) | static_cast<uint32_t>(y) << 16; }

// The octile heuristic to a fixed goal, scaled by the weight in Q10.
struct Octile {
  int gx, gy;  // padded goal coordinates
  bool weighted;
  uint64_t w_q10;

  Octile(Cell goal, double weight)
      : gx(goal.x + 1),
        gy(goal.y + 1),
        weighted(weight != 1.0),
        w_q10(static_cast<uint64_t>(std::llround(std::clamp(weight, 0.0, 1000.0) * 1024.0))) {}
  uint64_t operator()(int x, int y) const {
    const uint64_t dx = static_cast<uint64_t>(x > gx ? x - gx : gx - x);
    const uint64_t dy = static_cast<uint64_t>(y > gy ? y - gy : gy - y);
    const uint64_t h = dx < dy ? kDiagonalCost * dx + kStraightCost * (dy - dx)
                               : kDiagonalCost * dy + kStraightCost * (dx - dy);
    return weighted ? (h * w_q10) >> 10 : h;
  }
};

}  // namespace

const char* ToString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kStartOutside:
      return "start outside the grid";
    case PlanStatus::kGoalOutside:
      return "goal outside the grid";
    case PlanStatus::kStartBlocked:
      return "start blocked";
    case PlanStatus::kGoalBlocked:
      return "goal blocked";
    case PlanStatus::kUnreachable:
      return "goal unreachable";
    case PlanStatus::kGridTooLarge:
      return "grid too large";
  }
  return "?";
}

const char* ToString(SearchMethod m) {
  switch (m) {
    case SearchMethod::kCellByCell:
      return "cell by cell";
    case SearchMethod::kJumpPoints:
      return "jump points";
    case SearchMethod::kCanonical:
      return "canonical";
    case SearchMethod::kCoastal:
      return "coastal";
  }
  return "?";
}

double PlanResult::length_cells() const { return straight_moves + diagonal_moves * std::sqrt(2.0); }

PlanResult AStar::Plan(const CostGrid& grid, Cell start, Cell goal, const AStarOptions& options) {
  PlanResult r;
  if (grid.width() > kMaxGridSide || grid.height() > kMaxGridSide ||
      static_cast<long>(grid.width()) * grid.height() > kMaxGridCells) {
    r.status = PlanStatus::kGridTooLarge;
  } else if (!grid.Contains(start)) {
    r.status = PlanStatus::kStartOutside;
  } else if (!grid.Contains(goal)) {
    r.status = PlanStatus::kGoalOutside;
  } else if (grid.Blocked(start)) {
    r.status = PlanStatus::kStartBlocked;
  } else if (grid.Blocked(goal)) {
    r.status = PlanStatus::kGoalBlocked;
  } else {
    if (nodes_.size() != grid.padded_size()) {
      nodes_.assign(grid.padded_size(), 0);
      generation_ = 0;
    }
    if (generation_ >= kMaxGeneration) {  // stamps about to wrap: clear once
      std::fill(nodes_.begin(), nodes_.end(), 0);
      generation_ = 0;
    }
    ++generation_;
    const bool monotone = options.heuristic_weight <= 1.0;
    r.jump_points = options.jump_points && (!options.use_cell_costs || grid.costly_cells() == 0);
    int found = 0;
    if (r.jump_points) {
      if (options.heuristic_weight == 1.0) {
        const bool canonical = options.pruned == PrunedSearch::kCanonical ||
                               (options.pruned == PrunedSearch::kAuto &&
                                static_cast<double>(grid.isolated_blocked_cells()) >
                                    kClutteredFraction * static_cast<double>(grid.blocked_cells()));
        r.method = canonical ? SearchMethod::kCanonical : SearchMethod::kJumpPoints;
        found = canonical ? canonical_.Run(grid, start, goal, &r)
                          : exact_jump_.Run(grid, start, goal, &r);
      } else {
        r.method = SearchMethod::kJumpPoints;
        found = monotone ? JumpSearch(grid, start, goal, options, radix_, &r)
                         : JumpSearch(grid, start, goal, options, heap_, &r);
      }
      if (found < 0) r = PlanResult{};  // cannot happen; never return a broken path
    }
    if (!r.jump_points) {
      found = monotone ? Search(grid, start, goal, options, radix_, &r)
                       : Search(grid, start, goal, options, heap_, &r);
    }
    r.status = found > 0 ? PlanStatus::kOk : PlanStatus::kUnreachable;
  }
  return r;
}

template <typename OpenList>
bool AStar::Search(const CostGrid& grid, Cell start, Cell goal, const AStarOptions& options,
                   OpenList& open_list, PlanResult* r) {
  const uint32_t open = 2 * generation_, closed = open + 1;
  // Move cost by direction class and entered cell value.
  uint64_t step[2][256];
  for (int v = 0; v < 256; ++v) {
    const uint64_t c = options.use_cell_costs ? static_cast<uint64_t>(v) : 0;
    step[0][v] = kStraightCost + ((kStraightCost * c) >> kCostUnitShift);
    step[1][v] = kDiagonalCost + ((kDiagonalCost * c) >> kCostUnitShift);
  }
  const Octile heuristic(goal, options.heuristic_weight);
  const uint8_t* cells = grid.padded();
  const int stride = grid.stride();
  int offset[8];
  for (int d = 0; d < 8; ++d) offset[d] = kDirDy[d] * stride + kDirDx[d];
  const uint32_t goal_index = static_cast<uint32_t>(grid.Index(goal.x, goal.y));
  const uint32_t start_index = static_cast<uint32_t>(grid.Index(start.x, start.y));

  open_list.Clear();
  nodes_[start_index] = MakeNode(0, 0, open);
  open_list.Push(
      {heuristic(start.x + 1, start.y + 1), start_index, Pack(start.x + 1, start.y + 1)});
  bool found = false;
  while (!open_list.Empty()) {
    const internal::OpenEntry e = open_list.Pop();
    uint64_t& cur = nodes_[e.index];
    if (NodeStamp(cur) == closed) continue;  // stale duplicate
    cur = (cur & ~(uint64_t{0x1fff} << 51)) | static_cast<uint64_t>(closed) << 51;
    ++r->expanded;
    if (e.index == goal_index) {
      found = true;
      break;
    }
    const uint64_t g = NodeG(cur);
    const int ex = static_cast<int>(e.xy & 0xffff), ey = static_cast<int>(e.xy >> 16);
    bool free[4];
    for (int d = 0; d < 4; ++d) free[d] = cells[e.index + offset[d]] < kInflated;
    for (int d = 0; d < 8; ++d) {
      if (d < 4 ? !free[d] : !(free[kSideX[d]] && free[kSideY[d]])) continue;
      const uint32_t ni = static_cast<uint32_t>(static_cast<int>(e.index) + offset[d]);
      const uint8_t v = cells[ni];
      if (v >= kInflated) continue;
      uint64_t& n = nodes_[ni];
      const uint64_t ng = g + step[d >= 4][v];
      const uint32_t stamp = NodeStamp(n);
      if (stamp == closed || (stamp == open && NodeG(n) <= ng)) continue;
      n = MakeNode(ng, d, open);
      const int nx = ex + kDirDx[d], ny = ey + kDirDy[d];
      open_list.Push({ng + heuristic(nx, ny), ni, Pack(nx, ny)});
      ++r->pushed;
    }
  }
  if (!found) return false;

  r->cost = NodeG(nodes_[goal_index]);
  Cell c = goal;
  uint32_t i = goal_index;
  r->cells.push_back(c);
  while (i != start_index) {
    const int d = NodeDir(nodes_[i]);
    (d < 4 ? r->straight_moves : r->diagonal_moves)++;
    c = Cell{c.x - kDirDx[d], c.y - kDirDy[d]};
    i = static_cast<uint32_t>(static_cast<int>(i) - offset[d]);
    r->cells.push_back(c);
  }
  std::reverse(r->cells.begin(), r->cells.end());
  return true;
}

template <typename OpenList>
int AStar::JumpSearch(const CostGrid& grid, Cell start, Cell goal, const AStarOptions& options,
                      OpenList& open_list, PlanResult* r) {
  if (jump_closed_.size() != grid.padded_size()) {
    jump_closed_.assign(grid.padded_size(), 0);
    jump_via_.assign(grid.padded_size(), 0);
    jump_record_.assign(grid.padded_size(), 0);
    jump_via_record_.assign(grid.padded_size(), 0);
    jump_generation_ = 0;
  }
  if (jump_generation_ >= 255) {
    std::fill(jump_closed_.begin(), jump_closed_.end(), 0);
    std::fill(jump_via_.begin(), jump_via_.end(), 0);
    jump_generation_ = 0;
  }
  const uint8_t closed = static_cast<uint8_t>(++jump_generation_);
  uint8_t* is_closed = jump_closed_.data();
  uint8_t* via = jump_via_.data();
  const Octile heuristic(goal, options.heuristic_weight);
  const int stride = grid.stride();
  const uint64_t* rows = grid.row_bits();
  const uint64_t* cols = grid.col_bits();
  const uint64_t* stop_e = grid.stop_bits(CostGrid::kEast);
  const uint64_t* stop_w = grid.stop_bits(CostGrid::kWest);
  const uint64_t* stop_n = grid.stop_bits(CostGrid::kNorth);
  const uint64_t* stop_s = grid.stop_bits(CostGrid::kSouth);
  const long rw = grid.row_words(), cw = grid.col_words();
  const int gx = goal.x + 1, gy = goal.y + 1;  // padded coordinates
  const uint32_t goal_index = static_cast<uint32_t>(grid.Index(goal.x, goal.y));
  const uint32_t start_index = static_cast<uint32_t>(grid.Index(start.x, start.y));
  auto passable = [&](int x, int y) { return internal::Bit(rows + y * rw, x); };
  // Straight jump from (x, y) along x (dx = +-1): the x of the jump point
  // (a cell with a forced neighbour, or the goal), or -1.
  auto jump_x = [&](int x, int y, int dx) -> int {
    if (dx > 0) {
      const int s = internal::NextStop(stop_e + y * rw, x);
      if (y == gy && gx > x && gx <= s) return gx;
      return internal::Bit(rows + y * rw, s) ? s : -1;
    }
    const int s = internal::PrevStop(stop_w + y * rw, x);
    if (y == gy && gx < x && gx >= s) return gx;
    return internal::Bit(rows + y * rw, s) ? s : -1;
  };
  auto jump_y = [&](int x, int y, int dy) -> int {
    if (dy > 0) {
      const int s = internal::NextStop(stop_n + x * cw, y);
      if (x == gx && gy > y && gy <= s) return gy;
      return internal::Bit(cols + x * cw, s) ? s : -1;
    }
    const int s = internal::PrevStop(stop_s + x * cw, y);
    if (x == gx && gy < y && gy >= s) return gy;
    return internal::Bit(cols + x * cw, s) ? s : -1;
  };

  uint64_t cur_g = 0;
  auto relax = [&](int x, int y, int dir, uint64_t cost) {
    const uint32_t ni = static_cast<uint32_t>(y * stride + x);
    if (is_closed[ni] == closed) return;
    const uint64_t ng = cur_g + cost;
    open_list.Push({ng + heuristic(x, y), ni | static_cast<uint32_t>(dir) << 29, Pack(x, y)});
    ++r->pushed;
  };
  auto straight = [&](int x, int y, int dx, int dy) {
    if (dx) {
      const int j = jump_x(x, y, dx);
      if (j >= 0) {
        relax(j, y, Direction(dx, 0), kStraightCost * static_cast<uint64_t>(std::abs(j - x)));
      }
    } else {
      const int j = jump_y(x, y, dy);
      if (j >= 0) {
        relax(x, j, Direction(0, dy), kStraightCost * static_cast<uint64_t>(std::abs(j - y)));
      }
    }
  };
  // Diagonal jump. A cell from which a straight jump along either component
  // succeeds is a jump point; rather than pushing it and rescanning when it
  // is expanded, it is expanded in place (its straight successors pushed,
  // the diagonal continued) and remembered in jump_via_ for the unfolding:
  // the intermediate pruning of Harabor and Grastien 2014. A closed cell
  // ends the jump, as a push of it would be discarded.
  auto diagonal = [&](int x, int y, int dx, int dy) {
    const int dir = Direction(dx, dy);
    for (uint64_t run = kDiagonalCost;; run += kDiagonalCost) {
      if (!passable(x + dx, y) || !passable(x, y + dy) || !passable(x + dx, y + dy)) return;
      x += dx;
      y += dy;
      if (x == gx && y == gy) {
        relax(x, y, dir, run);
        return;
      }
      const int jx = jump_x(x, y, dx), jy = jump_y(x, y, dy);
      if (jx < 0 && jy < 0) continue;
      const uint32_t ci = static_cast<uint32_t>(y * stride + x);
      if (is_closed[ci] == closed) return;
      const uint64_t g = cur_g + run;
      if (via[ci] != closed || (jump_via_record_[ci] & kGMask) > g) {
        via[ci] = closed;
        jump_via_record_[ci] = g | static_cast<uint64_t>(dir) << 48;
      }
      if (jx >= 0) {
        relax(jx, y, Direction(dx, 0),
              run + kStraightCost * static_cast<uint64_t>(std::abs(jx - x)));
      }
      if (jy >= 0) {
        relax(x, jy, Direction(0, dy),
              run + kStraightCost * static_cast<uint64_t>(std::abs(jy - y)));
      }
    }
  };

  open_list.Clear();
  open_list.Push(
      {heuristic(start.x + 1, start.y + 1), start_index, Pack(start.x + 1, start.y + 1)});
  bool found = false;
  while (!open_list.Empty()) {
    const internal::OpenEntry e = open_list.Pop();
    const uint32_t index = e.index & 0x1fffffff;
    if (is_closed[index] == closed) continue;  // stale duplicate
    is_closed[index] = closed;
    ++r->expanded;
    const int x = static_cast<int>(e.xy & 0xffff), y = static_cast<int>(e.xy >> 16);
    const int d = static_cast<int>(e.index >> 29);
    cur_g = e.f - heuristic(x, y);  // exact: f was built as g + h(x, y)
    jump_record_[index] = cur_g | static_cast<uint64_t>(d) << 48;
    if (index == goal_index) {
      found = true;
      break;
    }
    const int dx = kDirDx[d], dy = kDirDy[d];
    if (index == start_index) {  // every direction
      for (int k = 0; k < 4; ++k) straight(x, y, kDirDx[k], kDirDy[k]);
      for (int k = 4; k < 8; ++k) diagonal(x, y, kDirDx[k], kDirDy[k]);
    } else if (dx != 0 && dy != 0) {
      straight(x, y, dx, 0);
      straight(x, y, 0, dy);
      diagonal(x, y, dx, dy);
    } else if (dx != 0) {
      straight(x, y, dx, 0);
      for (int s = -1; s <= 1; s += 2) {
        if (!passable(x - dx, y + s) && passable(x, y + s)) {
          straight(x, y, 0, s);
          diagonal(x, y, dx, s);
        }
      }
    } else {
      straight(x, y, 0, dy);
      for (int s = -1; s <= 1; s += 2) {
        if (!passable(x + s, y - dy) && passable(x + s, y)) {
          straight(x, y, s, 0);
          diagonal(x, y, s, dy);
        }
      }
    }
  }
  if (!found) return 0;

  // Unfold the jump point chain. Only arrival directions are recorded: walk
  // back from a jump point along its direction to the first closed or
  // intermediate cell whose g plus the distance walked equals the jump
  // point's g. The predecessor itself qualifies (closed records never change;
  // an intermediate record only drops, and a drop would have given this jump
  // point a lower g too), and any earlier match is an equally cheap
  // predecessor on the same, already scanned, line. The walk is bounded; if
  // it ever failed the caller falls back to the cell-by-cell search.
  r->cost = jump_record_[goal_index] & kGMask;
  Cell c = goal;
  uint32_t i = goal_index;
  uint64_t g = r->cost;
  int d = static_cast<int>(jump_record_[i] >> 48 & 7);
  r->cells.push_back(c);
  const size_t max_steps = grid.padded_size();
  while (i != start_index) {
    const uint64_t step = d < 4 ? kStraightCost : kDiagonalCost;
    const int offset = kDirDy[d] * stride + kDirDx[d];
    for (uint64_t walked = step;; walked += step) {
      c = Cell{c.x - kDirDx[d], c.y - kDirDy[d]};
      i = static_cast<uint32_t>(static_cast<int>(i) - offset);
      r->cells.push_back(c);
      (d < 4 ? r->straight_moves : r->diagonal_moves)++;
      if (!grid.Contains(c) || walked > g || r->cells.size() > max_steps) return -1;
      if (is_closed[i] == closed && (jump_record_[i] & kGMask) + walked == g) {
        g = jump_record_[i] & kGMask;
        d = static_cast<int>(jump_record_[i] >> 48 & 7);
        break;
      }
      if (via[i] == closed && (jump_via_record_[i] & kGMask) + walked == g) {
        g = jump_via_record_[i] & kGMask;
        d = static_cast<int>(jump_via_record_[i] >> 48 & 7);
        break;
      }
    }
  }
  std::reverse(r->cells.begin(), r->cells.end());
  return 1;
}

}  // namespace khep::planning
