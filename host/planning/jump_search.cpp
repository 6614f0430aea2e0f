// Exact jump point search (internal/jump_search.hpp): the same pruning and
// intermediate-point expansion as AStar::JumpSearch (astar.hpp), rebuilt for
// speed on grids where jump points are dense (25 % random obstacles). What
// it changes, and why (figures: astar-random, khep-bench astar):
//  - Open list: LatticeOpenList (internal/lattice_queue.hpp), keyed by the
//    octile f lattice, so a push is a vector append and the heap work is per
//    distinct f (about 10^4 per query) instead of per node (10^5).
//  - Per cell only a closed bit (128 KB for 1000 x 1000, stays in L2); no g
//    or direction arrays. Each expanded node appends one 8-byte record
//    (entry + parent record), and the path is unfolded from the records by
//    geometry: a node pushed from a diagonal walk lies on the row or column
//    of the walk's intermediate point, which is determined by the parent and
//    the final direction.
//  - g is carried as move counts (straight, diagonal), recovered at each pop
//    from the lattice point and the cell's heuristic; no division or
//    floating point.
//  - Each direction is a template instance, so the scans and side tests have
//    constant offsets and no direction branches.
#include "khep/planning/internal/jump_search.hpp"

#include <algorithm>
#include <cstdlib>

#include "khep/planning/astar.hpp"
#include "khep/planning/internal/jump.hpp"
#include "khep/planning/internal/path_check.hpp"

namespace khep::planning::internal {

namespace {

constexpr uint32_t kNoRecord = 0xffffffffu;
constexpr uint32_t kWordIndexMask = 0x0fffffffu;
constexpr uint32_t kStartDir = 8;  // the start: expand every direction

constexpr int DirOf(int dx, int dy) {
  return dx > 0   ? (dy > 0   ? 4
                     : dy < 0 ? 6
                              : 0)
         : dx < 0 ? (dy > 0   ? 5
                     : dy < 0 ? 7
                              : 1)
                  : (dy > 0 ? 2 : 3);
}

// Octile heuristic of padded cell (x, y) in lattice form h = S * a + D * b.
inline void HeuristicCounts(int x, int y, int gx, int gy, int64_t* a, int64_t* b) {
  const int ax = std::abs(x - gx), ay = std::abs(y - gy);
  const int mn = std::min(ax, ay);
  *a = std::max(ax, ay) - mn;
  *b = mn;
}

}  // namespace

template <int DX>
int ExactJumpSearch::JumpX(int x, int y) const {
  if (DX > 0) {
    const int s = NextStop(stop_e_ + y * rw_, x);
    if (y == gy_ && gx_ > x && gx_ <= s) return gx_;
    return Bit(rows_ + y * rw_, s) ? s : -1;
  }
  const int s = PrevStop(stop_w_ + y * rw_, x);
  if (y == gy_ && gx_ < x && gx_ >= s) return gx_;
  return Bit(rows_ + y * rw_, s) ? s : -1;
}

template <int DY>
int ExactJumpSearch::JumpY(int x, int y) const {
  if (DY > 0) {
    const int s = NextStop(stop_n_ + x * cw_, y);
    if (x == gx_ && gy_ > y && gy_ <= s) return gy_;
    return Bit(cols_ + x * cw_, s) ? s : -1;
  }
  const int s = PrevStop(stop_s_ + x * cw_, y);
  if (x == gx_ && gy_ < y && gy_ >= s) return gy_;
  return Bit(cols_ + x * cw_, s) ? s : -1;
}

// Push (x, y), reached from the node being expanded by `straight` straight
// and `diagonal` diagonal moves, arriving in direction dir.
inline void ExactJumpSearch::Relax(int x, int y, int dir, uint32_t straight, uint32_t diagonal) {
  if (Closed(x, y)) return;
  int64_t ha, hb;
  HeuristicCounts(x, y, gx_, gy_, &ha, &hb);
  // f - f(start) = S * a + D * b = U * i + V * j (lattice_queue.hpp); a is
  // even and i, j >= 0 for a consistent octile heuristic.
  const int64_t a = cur_s_ + straight + ha - a0_, b = cur_d_ + diagonal + hb - b0_;
  const int64_t i = a + b, j = b + a / 2;
  open_.Push(static_cast<uint32_t>(i), static_cast<uint32_t>(j),
             JumpEntry{static_cast<uint32_t>(y * stride_ + x) | static_cast<uint32_t>(dir) << 28,
                       cur_record_});
  ++pushed_;
}

template <int DX>
void ExactJumpSearch::StraightX(int x, int y) {
  const int j = JumpX<DX>(x, y);
  if (j >= 0) Relax(j, y, DirOf(DX, 0), static_cast<uint32_t>(DX > 0 ? j - x : x - j), 0);
}

template <int DY>
void ExactJumpSearch::StraightY(int x, int y) {
  const int j = JumpY<DY>(x, y);
  if (j >= 0) Relax(x, j, DirOf(0, DY), static_cast<uint32_t>(DY > 0 ? j - y : y - j), 0);
}

// Diagonal jump with intermediate points expanded in place (astar.cpp's
// diagonal lambda, same rules): a closed intermediate point ends the walk.
template <int DX, int DY>
void ExactJumpSearch::Diagonal(int x, int y) {
  for (uint32_t k = 1;; ++k) {
    if (!Passable(x + DX, y + DY) || !Passable(x + DX, y) || !Passable(x, y + DY)) return;
    x += DX;
    y += DY;
    if (x == gx_ && y == gy_) {
      Relax(x, y, DirOf(DX, DY), 0, k);
      return;
    }
    const int jx = JumpX<DX>(x, y), jy = JumpY<DY>(x, y);
    if ((jx & jy) < 0) continue;  // both -1: no jump point from here
    if (Closed(x, y)) return;
    if (jx >= 0) Relax(jx, y, DirOf(DX, 0), static_cast<uint32_t>(DX > 0 ? jx - x : x - jx), k);
    if (jy >= 0) Relax(x, jy, DirOf(0, DY), static_cast<uint32_t>(DY > 0 ? jy - y : y - jy), k);
  }
}

// A node reached by a straight move: its natural successor straight on, and
// for each side with a forced neighbour the side jump and the diagonal.
template <int DX>
void ExactJumpSearch::ArrivedX(int x, int y) {
  StraightX<DX>(x, y);
  if (!Passable(x - DX, y + 1) && Passable(x, y + 1)) {
    StraightY<1>(x, y);
    Diagonal<DX, 1>(x, y);
  }
  if (!Passable(x - DX, y - 1) && Passable(x, y - 1)) {
    StraightY<-1>(x, y);
    Diagonal<DX, -1>(x, y);
  }
}

template <int DY>
void ExactJumpSearch::ArrivedY(int x, int y) {
  StraightY<DY>(x, y);
  if (!Passable(x + 1, y - DY) && Passable(x + 1, y)) {
    StraightX<1>(x, y);
    Diagonal<1, DY>(x, y);
  }
  if (!Passable(x - 1, y - DY) && Passable(x - 1, y)) {
    StraightX<-1>(x, y);
    Diagonal<-1, DY>(x, y);
  }
}

int ExactJumpSearch::Run(const CostGrid& grid, Cell start, Cell goal, PlanResult* r) {
  rw_ = grid.row_words();
  cw_ = grid.col_words();
  stride_ = grid.stride();
  rows_ = grid.row_bits();
  cols_ = grid.col_bits();
  stop_e_ = grid.stop_bits(CostGrid::kEast);
  stop_w_ = grid.stop_bits(CostGrid::kWest);
  stop_n_ = grid.stop_bits(CostGrid::kNorth);
  stop_s_ = grid.stop_bits(CostGrid::kSouth);
  closed_.assign(static_cast<size_t>(rw_) * (grid.height() + 2), 0);
  records_.clear();
  open_.Clear();
  pushed_ = 0;
  gx_ = goal.x + 1;
  gy_ = goal.y + 1;
  HeuristicCounts(start.x + 1, start.y + 1, gx_, gy_, &a0_, &b0_);
  const uint32_t goal_index = static_cast<uint32_t>(grid.Index(goal.x, goal.y));
  // y = index / stride by multiply and shift: exact because index * 2^-42
  // error stays below 1 / stride for the grid sizes AStar accepts.
  const uint64_t inv_stride = (uint64_t{1} << 42) / static_cast<uint64_t>(stride_) + 1;

  open_.Push(
      0, 0,
      JumpEntry{static_cast<uint32_t>(grid.Index(start.x, start.y)) | kStartDir << 28, kNoRecord});
  while (!open_.Empty()) {
    uint32_t li, lj;
    const JumpEntry e = open_.Pop(&li, &lj);
    const uint32_t index = e.word & kWordIndexMask;
    const int y = static_cast<int>((index * inv_stride) >> 42);
    const int x = static_cast<int>(index) - y * stride_;
    uint64_t& word = closed_[static_cast<size_t>(y) * rw_ + (x >> 6)];
    const uint64_t bit = uint64_t{1} << (x & 63);
    if (word & bit) continue;  // stale duplicate
    word |= bit;
    ++r->expanded;
    cur_record_ = static_cast<uint32_t>(records_.size());
    records_.push_back(e);
    {
      int64_t ha, hb;
      HeuristicCounts(x, y, gx_, gy_, &ha, &hb);
      const int64_t a = 2 * (static_cast<int64_t>(li) - lj);
      const int64_t b = 2 * static_cast<int64_t>(lj) - li;
      cur_s_ = a - ha + a0_;
      cur_d_ = b - hb + b0_;
    }
    if (index == goal_index) {
      r->pushed = pushed_;
      r->cost = static_cast<uint64_t>(cur_s_) * kStraightCost +
                static_cast<uint64_t>(cur_d_) * kDiagonalCost;
      return Unfold(grid, cur_record_, r);
    }
    switch (e.word >> 28) {
      case 0:
        ArrivedX<1>(x, y);
        break;
      case 1:
        ArrivedX<-1>(x, y);
        break;
      case 2:
        ArrivedY<1>(x, y);
        break;
      case 3:
        ArrivedY<-1>(x, y);
        break;
      case kStartDir:
        StraightX<1>(x, y);
        StraightX<-1>(x, y);
        StraightY<1>(x, y);
        StraightY<-1>(x, y);
        Diagonal<1, 1>(x, y);
        Diagonal<-1, 1>(x, y);
        Diagonal<1, -1>(x, y);
        Diagonal<-1, -1>(x, y);
        break;
      default:
        break;  // diagonal arrivals are pushed only at the goal
    }
  }
  r->pushed = pushed_;
  return 0;
}

// Rebuild the cell path from the records. For a node C with parent P and
// final direction d: a straight d along x means C was reached from P either
// directly on P's row or from the intermediate point V = (P.x + k dx, C.y),
// k = |C.y - P.y|, reached by k diagonal steps (dx, sign(C.y - P.y)); along
// y likewise; a diagonal d is a diagonal line from P. Every step is checked
// to stay in the grid and to end exactly at P, and the move counts must give
// the cost the search found; otherwise -1.
int ExactJumpSearch::Unfold(const CostGrid& grid, uint32_t goal_record, PlanResult* r) const {
  std::vector<Cell>& out = r->cells;
  out.clear();
  const uint64_t inv_stride = (uint64_t{1} << 42) / static_cast<uint64_t>(stride_) + 1;
  auto cell_of = [&](uint32_t word, int* x, int* y) {
    const uint32_t index = word & kWordIndexMask;
    *y = static_cast<int>((index * inv_stride) >> 42);
    *x = static_cast<int>(index) - *y * stride_;
  };
  const size_t max_cells = grid.padded_size();
  int straight = 0, diagonal = 0;
  int cx, cy;
  cell_of(records_[goal_record].word, &cx, &cy);
  out.push_back(Cell{cx - 1, cy - 1});
  // Step from (cx, cy) by (sx, sy) n times, appending each cell.
  auto walk = [&](int sx, int sy, int n) {
    for (int k = 0; k < n; ++k) {
      cx += sx;
      cy += sy;
      out.push_back(Cell{cx - 1, cy - 1});
    }
    (sx != 0 && sy != 0 ? diagonal : straight) += n;
  };
  uint32_t rec = goal_record;
  while (records_[rec].parent != kNoRecord) {
    const JumpEntry& e = records_[rec];
    if (e.parent >= records_.size()) return -1;
    int px, py;
    cell_of(records_[e.parent].word, &px, &py);
    const int d = static_cast<int>(e.word >> 28);
    if (d > 7 ||
        out.size() + static_cast<size_t>(std::abs(cx - px) + std::abs(cy - py)) > max_cells) {
      return -1;
    }
    const int dx = kDirDx[d], dy = kDirDy[d];
    if (d >= 4) {  // diagonal line from P
      const int n = std::abs(cx - px);
      if (n == 0 || cx - px != dx * n || cy - py != dy * n) return -1;
      walk(-dx, -dy, n);
    } else if (dx != 0) {
      const int k = std::abs(cy - py), vx = px + k * dx;
      const int m = (cx - vx) * dx;  // straight steps after V
      if (m <= 0) return -1;
      walk(-dx, 0, m);
      if (k > 0) walk(-dx, cy > py ? -1 : 1, k);
    } else {
      const int k = std::abs(cx - px), vy = py + k * dy;
      const int m = (cy - vy) * dy;
      if (m <= 0) return -1;
      walk(0, -dy, m);
      if (k > 0) walk(cx > px ? -1 : 1, -dy, k);
    }
    if (cx != px || cy != py) return -1;
    rec = e.parent;
  }
  return FinishPath(straight, diagonal, r);
}

}  // namespace khep::planning::internal
