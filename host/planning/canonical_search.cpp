// Canonical A* (internal/canonical_search.hpp): A* cell by cell with the
// jump point search's neighbour pruning (Sturtevant and Rabin, "Canonical
// Orderings on Grids", IJCAI 2016) but no jumping. Every cell is a node; a
// node's successors are the natural and forced neighbours of its arrival
// direction (astar.hpp's JPS rules, no corner cutting). Among scattered
// single-cell obstacles jump points are dense (1.4 stop bits per passable
// cell at 25 %) and jump point search spends its time in short scans and
// cell-by-cell diagonal walks with two scans per step; this search, whose
// expansion is a few table lookups, is faster there although it expands
// three times the nodes (astar-random: 336 k against 115 k), and on random
// clutter from 2 % to 30 % (README.md). Along walls and corridors jump
// point search skips whole runs and wins by far (astar-maze: about 20x).
//
// Per expansion:
//  - the cell's closed bit (a flat bitset here), tested and set.
//  - successors = canonical[arrival][passability] less the dead ends: one
//    table lookup (internal/canonical_moves.hpp) for the pruning, corner
//    cutting and blocked cells together, on the low byte of CostGrid's
//    neighbour mask; its high byte removes the neighbours that would expand
//    nothing, or only more dead ends (costmap.hpp, kDeadEndDepth), unless
//    the goal is that close. astar-random: 241 k cells expanded instead of
//    336 k, same paths.
//  - per successor one closed-bit test (pushing closed cells only makes
//    stale entries) and the bucket from a class table: with the octile
//    heuristic a move's reduced cost is one of six lattice steps
//    (lattice_queue.hpp), fixed by the move and where the cell lies
//    relative to the goal (which side of the goal's row, column and
//    diagonals; one table load per axis). The six target buckets of the
//    current lattice point are looked up once per point, so a push is an
//    append to a linked list, and a point reached for the first time is
//    scheduled when the current one is done.
//  - prefetches: each successor's neighbour mask, and for the entry after
//    the one popped, its closed word and mask (both are needed before the
//    next expansion can start; about 10 % of the time each on astar-random).
// Nothing per cell but a closed bit and the arrival move (1 byte, written
// when the cell is closed); the path is read back through the arrival moves.
#include "khep/planning/internal/canonical_search.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <functional>

#include "khep/planning/astar.hpp"
#include "khep/planning/internal/canonical_moves.hpp"
#include "khep/planning/internal/path_check.hpp"

namespace khep::planning::internal {

namespace {

constexpr uint32_t kNone = 0xffffffffu;
constexpr uint32_t kEntryIndexMask = 0x0fffffffu;
constexpr uint64_t kU = LatticeOpenList::kU, kV = LatticeOpenList::kV;
constexpr uint32_t kSide = LatticeOpenList::kSide;
constexpr uint64_t kSpill = LatticeOpenList::kSpill;

// The six reduced-cost steps (i, j) of lattice_queue.hpp.
constexpr int kStepI[6] = {0, 1, 0, 1, 2, 2};
constexpr int kStepJ[6] = {0, 0, 1, 1, 1, 2};

// Where a cell lies relative to the goal, as far as the reduced costs of its
// moves depend on it: the signs of x - gx and y - gy, and |x - gx| - |y - gy|
// clamped to -2..2 (h is linear in the cell within each such region and
// every move changes the clamped difference by at most 2).
inline int RegionOf(int rx, int ry) {
  const int sx = (rx > 0) - (rx < 0) + 1, sy = (ry > 0) - (ry < 0) + 1;
  const int e = std::clamp(std::abs(rx) - std::abs(ry), -2, 2);
  return sx + 3 * sy + 9 * (e + 2);
}
constexpr int kRegions = 45;

struct Tables {
  // step[region][move code] -> index into kStepI / kStepJ.
  uint8_t step[kRegions][9];

  Tables() {
    // Reduced costs from the octile formula on cells around a goal at the
    // origin; every region occurs within 6 cells of it.
    const auto h = [](int64_t ax, int64_t ay) {
      const int64_t mn = std::min(ax, ay), mx = std::max(ax, ay);
      return static_cast<int64_t>(kStraightCost) * (mx - mn) +
             static_cast<int64_t>(kDiagonalCost) * mn;
    };
    std::memset(step, 0, sizeof step);
    for (int rx = -6; rx <= 6; ++rx) {
      for (int ry = -6; ry <= 6; ++ry) {
        for (int k = 0; k < 9; ++k) {
          if (k == 4) continue;
          const int dx = CodeDx(k), dy = CodeDy(k);
          const int64_t cost = dx != 0 && dy != 0 ? kDiagonalCost : kStraightCost;
          const int64_t reduced =
              cost + h(std::abs(rx + dx), std::abs(ry + dy)) - h(std::abs(rx), std::abs(ry));
          for (int q = 0; q < 6; ++q) {
            if (reduced == static_cast<int64_t>(kStepI[q] * kU + kStepJ[q] * kV)) {
              step[RegionOf(rx, ry)][k] = static_cast<uint8_t>(q);
            }
          }
        }
      }
    }
  }
};

const Tables& GetTables() {
  static const Tables tables;
  return tables;
}

}  // namespace

int CanonicalSearch::Run(const CostGrid& grid, Cell start, Cell goal, PlanResult* r) {
  const Tables& tables = GetTables();
  const int stride = grid.stride();
  const size_t n = grid.padded_size();
  closed_.assign((n + 63) / 64 + 1, 0);
  if (arrival_.size() != n) arrival_.assign(n, 0);
  if (head_.empty()) head_.assign(static_cast<size_t>(kSide) * kSide, kNone);
  for (uint32_t p : touched_) head_[p] = kNone;
  touched_.clear();
  heap_.clear();
  spill_.Clear();

  const uint16_t* neighbours = grid.neighbour_masks();
  const int gx = goal.x + 1, gy = goal.y + 1;
  const uint32_t goal_index = static_cast<uint32_t>(grid.Index(goal.x, goal.y));
  const uint32_t start_index = static_cast<uint32_t>(grid.Index(start.x, start.y));
  int offset[9];
  for (int k = 0; k < 9; ++k) offset[k] = CodeDy(k) * stride + CodeDx(k);
  // RegionOf(x - gx, y - gy) by table: per column |x - gx| and the x sign
  // term, per row the same for y, and the clamped difference term.
  const int w = grid.width() + 2, h = grid.height() + 2;
  col_.resize(static_cast<size_t>(w));
  row_.resize(static_cast<size_t>(h));
  for (int x = 0; x < w; ++x) {
    col_[x] = std::abs(x - gx) * 256 + ((x > gx) - (x < gx) + 1);
  }
  for (int y = 0; y < h; ++y) {
    row_[y] = std::abs(y - gy) * 256 - 3 * ((y > gy) - (y < gy) + 1);
  }
  const int span = std::max(w, h);
  region_e_.resize(2 * static_cast<size_t>(span) + 1);
  for (int e = -span; e <= span; ++e)
    region_e_[e + span] = static_cast<uint8_t>(9 * (std::clamp(e, -2, 2) + 2));
  const uint8_t* region_e = region_e_.data() + span;
  // y = index / stride by multiply and shift (exact for AStar's grid sizes).
  const uint64_t inv_stride = (uint64_t{1} << 42) / static_cast<uint64_t>(stride) + 1;

  // The lattice point being popped (cur_i, cur_j) and where its successors
  // go: point + step q (tp[q], f excess tex[q]) has its list head in hv[q],
  // a local (hv[0] is the list being popped); hv[1..5] are read from head_
  // when the point is taken and written back before the next one is. `fast`:
  // all six targets lie inside the lattice and the search has not spilled.
  uint32_t cur_i = 0, cur_j = 0;
  uint32_t hv[6], tp[6];
  uint64_t tex[6];
  bool spilling = false, fast = true;
  uint32_t was_empty = 0x3e;  // bit q: hv[q] was empty when the point was taken
  for (int q = 0; q < 6; ++q) {
    tex[q] = kStepI[q] * kU + kStepJ[q] * kV;
    tp[q] = kStepI[q] * kSide + kStepJ[q];
    hv[q] = kNone;
  }
  // Nodes as a raw array and a count (the vector's size is only ever grown,
  // so a query reuses the previous one's memory); an expansion pushes at
  // most 8, so the room is checked once per expansion.
  if (nodes_.size() < 4096) nodes_.resize(4096);
  Node* nodes = nodes_.data();
  size_t used = 0, room = nodes_.size();
  nodes[used] = Node{start_index | 4u << 28, kNone};
  hv[0] = static_cast<uint32_t>(used++);
  size_t spilled = 0, expanded = 0;  // pushes: used + spilled
  bool found = false;
  // The loop's state is all in locals: the arrival store is a byte store,
  // which may alias any memory reachable through a pointer.
  uint64_t* const closed = closed_.data();
  uint8_t* const arrival_of = arrival_.data();
  const int32_t* const col = col_.data();
  const int32_t* const row = row_.data();
  const uint16_t* const successors = &GetCanonicalMoves().successors[0][0];
  const uint32_t dead_end_reach =
      static_cast<uint32_t>(CostGrid::kDeadEndDepth) * (static_cast<uint32_t>(stride) + 1);
  for (;;) {
    uint32_t entry;
    if (hv[0] != kNone) {
      const Node node = nodes[hv[0]];
      hv[0] = node.next;
      entry = node.entry;
      if (node.next != kNone) {  // the list's next: its closed word and mask
        const uint32_t ahead = nodes[node.next].entry & kEntryIndexMask;
        __builtin_prefetch(closed + (ahead >> 6));
        __builtin_prefetch(neighbours + ahead);
      }
    } else {
      if (!spilling) {
        for (int q = 1; q < 6; ++q) {
          if (tex[q] < kSpill) head_[tp[q]] = hv[q];
          if ((was_empty >> q & 1) && hv[q] != kNone) {  // first entries: schedule it
            touched_.push_back(tp[q]);
            heap_.push_back({tex[q], tp[q]});
            std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
          }
        }
      }
      bool have_entry = false;
      if (!heap_.empty()) {
        std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
        const uint32_t point = heap_.back().second;
        heap_.pop_back();
        cur_i = point / kSide;
        cur_j = point % kSide;
        hv[0] = head_[point];
      } else if (!spill_.Empty()) {  // past the lattice: every pop re-targets
        const Spilled s = spill_.Pop();
        spilling = true;
        cur_i = s.i;
        cur_j = s.j;
        entry = s.entry;
        have_entry = true;
        hv[0] = kNone;
      } else {
        r->pushed = used + spilled;
        r->expanded = expanded;
        return 0;
      }
      was_empty = 0;
      for (int q = 1; q < 6; ++q) {
        const uint32_t i = cur_i + kStepI[q], j = cur_j + kStepJ[q];
        tex[q] = i * kU + j * kV;
        tp[q] = i * kSide + j;
        hv[q] = !spilling && tex[q] < kSpill ? head_[tp[q]] : kNone;
        was_empty |= static_cast<uint32_t>(hv[q] == kNone) << q;
      }
      tex[0] = cur_i * kU + cur_j * kV;
      fast = !spilling && tex[5] < kSpill;  // step 5 is the largest
      if (!have_entry) continue;
    }
    // Expand entry; a successor with the same f (reduced cost 0) would be
    // pushed onto the list being popped and come straight back, so the first
    // such one is expanded next in place instead (same order class, no list
    // traffic; on astar-random about half the successors).
    for (;;) {
      const uint32_t index = entry & kEntryIndexMask;
      const uint64_t word = closed[index >> 6];
      const uint64_t bit = uint64_t{1} << (index & 63);
      if (word & bit) break;  // stale duplicate
      closed[index >> 6] = word | bit;
      const uint32_t arrival = entry >> 28;
      arrival_of[index] = static_cast<uint8_t>(arrival);
      ++expanded;
      if (index == goal_index) {
        found = true;
        break;
      }
      const int y = static_cast<int>((index * inv_stride) >> 42);
      const int x = static_cast<int>(index) - y * stride;
      // col - row: (|x - gx| - |y - gy|) * 256 + the two sign terms (0..8).
      const int32_t d = col[x] - row[y];
      const uint8_t* step = tables.step[(d & 255) + region_e[d >> 8]];
      // The canonical moves, less those into dead ends (CostGrid's high
      // byte), unless the goal may be among what they would reach: an index
      // difference above depth * (stride + 1) puts it more than depth cells
      // away in x or y.
      const unsigned here = neighbours[index];
      unsigned next = successors[arrival * 256 + (here & 0xffu)];
      const uint32_t to_goal = index > goal_index ? index - goal_index : goal_index - index;
      if (to_goal > dead_end_reach) next &= ~MovesOf(here >> 8);
      if (used + 8 > room) {
        nodes_.resize(2 * room);
        nodes = nodes_.data();
        room = nodes_.size();
      }
      uint32_t kept = kNone;
      while (next != 0) {
        const int k = __builtin_ctz(next);
        next &= next - 1;
        const uint32_t child = index + static_cast<uint32_t>(offset[k]);
        __builtin_prefetch(neighbours + child);
        const int q = step[k];
        const uint32_t e = child | static_cast<uint32_t>(k) << 28;
        if (closed[child >> 6] >> (child & 63) & 1) continue;
        if (q == 0 && kept == kNone) {
          kept = e;
          continue;
        }
        if (fast || (!spilling && tex[q] < kSpill)) {
          const uint32_t old = hv[q];
          nodes[used] = Node{e, old};
          hv[q] = static_cast<uint32_t>(used++);
        } else {
          spill_.Push(Spilled{tex[q], e, cur_i + kStepI[q], cur_j + kStepJ[q]});
          ++spilled;
        }
      }
      if (kept == kNone) break;
      entry = kept;
    }
    if (found) break;
  }
  r->pushed = used + spilled;
  r->expanded = expanded;

  // g(goal) = f(goal) = h(start) + the lattice excess; the path walks the
  // arrival moves back. The counts must give that cost (a bug guard).
  {
    const int ax = std::abs(start.x + 1 - gx), ay = std::abs(start.y + 1 - gy);
    r->cost = kStraightCost * static_cast<uint64_t>(std::max(ax, ay) - std::min(ax, ay)) +
              kDiagonalCost * static_cast<uint64_t>(std::min(ax, ay)) + cur_i * kU + cur_j * kV;
  }
  std::vector<Cell>& out = r->cells;
  out.clear();
  int straight = 0, diagonal = 0;
  uint32_t i = goal_index;
  for (;;) {
    const int y = static_cast<int>((i * inv_stride) >> 42);
    out.push_back(Cell{static_cast<int>(i) - y * stride - 1, y - 1});
    if (i == start_index) break;
    const int k = arrival_[i];
    if (k == 4 || out.size() > n) return -1;
    (CodeDx(k) != 0 && CodeDy(k) != 0 ? diagonal : straight)++;
    i = static_cast<uint32_t>(static_cast<int>(i) - offset[k]);
    if (!(closed_[i >> 6] >> (i & 63) & 1)) return -1;
  }
  return FinishPath(straight, diagonal, r);
}

}  // namespace khep::planning::internal
