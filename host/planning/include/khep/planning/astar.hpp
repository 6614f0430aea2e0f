// A* over a CostGrid (Hart, Nilsson and Raphael, "A Formal Basis for the
// Heuristic Determination of Minimum Cost Paths", IEEE TSSC 4(2), 1968).
//
// Moves: 8-connected. A straight move costs kStraightCost, a diagonal one
// kDiagonalCost, each times (1 + c / 16) for the cost c of the cell entered
// (CostGrid). A diagonal is refused when either of the two straight cells it
// passes between is blocked (no corner cutting); blocked = kInflated or
// kLethal.
//
// Why these integers: a path with s straight and d diagonal moves has octile
// length T = s + d sqrt(2). 10/14 (or 1000/1414) misorders paths whose true
// lengths differ by less than about d * 0.0142 (or d * 0.0002) cells, so on
// a 1000 x 1000 grid A* can return a path longer than optimal.
// D / S = 3880899 / 2744210 is a convergent of sqrt(2) with D^2 - 2 S^2 = 1
// (Pell), so |D - S sqrt(2)| = 1 / (D + S sqrt(2)), about 9.1e-8. Two paths
// of at most N moves with T_P != T_Q differ by |ds + dd sqrt(2)| =
// |ds^2 - 2 dd^2| / |ds - dd sqrt(2)| >= 1 / ((1 + sqrt(2)) N), while the
// integer costs misstate that difference by at most N |D - S sqrt(2)| / S,
// i.e. N / (2 sqrt(2) S^2) cells. Integer order is therefore true order
// whenever S >= 0.924 N: for paths up to 2.97 million moves, more than any
// simple path in the largest grid accepted (kMaxGridCells). So without cell
// costs the returned path is a true shortest octile path, not an optimum of
// a rounded metric. Doubles would be exact in practice but not provably
// (rounding over 10^6 additions) and cost more to store and compare.
//
// Heuristic: the octile distance in the same integers, consistent for these
// move costs (cell costs only add), times heuristic_weight. Weight 1 gives
// optimal paths; weight w > 1 is weighted A* (Pohl 1970) without reopening:
// cost at most w times optimal, usually with far fewer expansions. Ties on f
// go to the most recently generated node (deepest first), which keeps the
// expansions near the path.
//
// Jump point search (Harabor and Grastien, "Online Graph Pruning for
// Pathfinding on Grid Maps", AAAI 2011), in the no-corner-cutting form of
// their "Improving Jump Point Search" (ICAPS 2014), with straight jumps
// scanned 64 cells at a time over the CostGrid's passability bitsets and
// diagonal jump points expanded in place (that paper's intermediate
// pruning): on a grid without cell costs the search expands only jump points
// and returns a path of the same, optimal, cost (possibly another path of
// equal cost). With no corner cutting a straight move to n has a forced
// neighbour on side s when the cell beside n's parent on that side is
// blocked and the cell beside n is free; a diagonal move has none.
//
// Canonical A* (Sturtevant and Rabin, "Canonical Orderings on Grids", IJCAI
// 2016): the same neighbour pruning without the jumps, every cell a node,
// each expansion a few table lookups (canonical_search.cpp), and no push of
// a neighbour that would lead nowhere (CostGrid's dead-end bits,
// costmap.hpp). Among scattered single-cell obstacles jump points are so
// dense that the jumps buy little and cost scans; there canonical A* is
// faster (README.md).
//
// Which search runs (Plan): jump_points false, or cell costs in use on a
// grid that has costly cells -> cell by cell (Search). Otherwise, at weight
// 1: canonical A* on a cluttered grid (PrunedSearch::kAuto,
// kClutteredFraction), else the exact jump point search (jump_search.cpp);
// at any other weight: JumpSearch. PlanResult::method says which ran.
//
// Implementation. Weight 1 without cell costs (internal/jump_search.hpp,
// internal/canonical_search.hpp): the open list is keyed by the f lattice
// (internal/lattice_queue.hpp: with the octile heuristic every f is
// f(start) + i U + j V, i, j >= 0, so equal f are exactly equal lattice
// points, one LIFO list each, and only the distinct f go through a heap);
// per cell only a closed bit (and, for canonical A*, the arrival move), so
// the working set stays in cache and a query clears 128 KB. Other cases
// (this file's Search and JumpSearch): compact per-cell state with
// generation stamps, so a new query does not clear memory (cell by cell: one
// 64-bit word holding g in 48 bits, the move that reached the cell and the
// stamp; jump search: 1-byte stamps, with g and direction carried by the
// open list entries); 16 bytes per cell of a 1000 x 1000 grid did not stay
// in cache and cost 3x. The CostGrid's blocked ring replaces bounds tests.
// Open lists use lazy deletion (a re-pushed node's stale entries are
// skipped on pop) and serve equal f newest first: a radix heap for
// monotone keys (weight <= 1), a binary heap for weight > 1 (inconsistent
// keys). No allocation per node; open lists and state grow once and are
// reused.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "khep/planning/costmap.hpp"
#include "khep/planning/internal/canonical_search.hpp"
#include "khep/planning/internal/jump_search.hpp"
#include "khep/planning/internal/open_list.hpp"

namespace khep::planning {

constexpr uint64_t kStraightCost = 2744210;
constexpr uint64_t kDiagonalCost = 3880899;
static_assert(kDiagonalCost * kDiagonalCost - 2 * kStraightCost * kStraightCost == 1,
              "kDiagonalCost / kStraightCost must be a Pell convergent of sqrt(2)");

// Largest grid the planner accepts: sides up to kMaxGridSide (coordinates
// are 16-bit in the open list) and at most kMaxGridCells cells, so that
// every simple path's cost fits the 48-bit g even at kMaxCost everywhere,
// and the exactness argument above holds.
constexpr int kMaxGridSide = 65534;
constexpr long kMaxGridCells = 1L << 21;

// Octile distance between two cells in move-cost units, at weight 1:
// kDiagonalCost * min(|dx|, |dy|) + kStraightCost * (max - min).
inline uint64_t OctileDistance(Cell a, Cell b) {
  const uint64_t dx = static_cast<uint64_t>(a.x > b.x ? a.x - b.x : b.x - a.x);
  const uint64_t dy = static_cast<uint64_t>(a.y > b.y ? a.y - b.y : b.y - a.y);
  return dx < dy ? kDiagonalCost * dx + kStraightCost * (dy - dx)
                 : kDiagonalCost * dy + kStraightCost * (dx - dy);
}

enum class PlanStatus {
  kOk,
  kStartOutside,  // start not in the grid
  kGoalOutside,
  kStartBlocked,  // start cell is kInflated or kLethal
  kGoalBlocked,
  kUnreachable,   // no path: the goal's component differs from the start's
  kGridTooLarge,  // beyond kMaxGridSide or kMaxGridCells
};
const char* ToString(PlanStatus s);

// Which symmetry-pruned search Plan may use when moves cost their length
// alone (see the file comment). kAuto: canonical A* at weight 1 on a
// cluttered grid (CostGrid::isolated_blocked_cells() > kClutteredFraction *
// blocked_cells(): many single-cell obstacles), else jump point search.
// Canonical A* needs weight 1; at other weights jump point search is used
// whatever this says.
enum class PrunedSearch { kAuto, kJumpPoints, kCanonical };
constexpr double kClutteredFraction = 0.05;

// What Plan actually ran.
// kCoastal: CoastalPlanner's search over (cell, uncertainty) (coastal.hpp).
enum class SearchMethod { kCellByCell, kJumpPoints, kCanonical, kCoastal };
const char* ToString(SearchMethod m);

struct AStarOptions {
  // Multiplies the heuristic: 1 optimal, > 1 greedier, 0 Dijkstra. >= 0.
  double heuristic_weight = 1.0;
  // Add the grid's cell costs to the moves (false: pure octile length).
  bool use_cell_costs = true;
  // Allow a symmetry-pruned search (jump point search or canonical A*) when
  // every move costs its length alone (no cell costs in use, or
  // CostGrid::costly_cells() == 0). Same path cost, less work; false forces
  // the plain cell-by-cell search.
  bool jump_points = true;
  PrunedSearch pruned = PrunedSearch::kAuto;
};

struct PlanResult {
  PlanStatus status = PlanStatus::kUnreachable;
  // Start to goal inclusive, each step to one of the 8 neighbours; empty
  // unless status is kOk.
  std::vector<Cell> cells;
  uint64_t cost = 0;  // total move cost, kStraightCost per cell side
  int straight_moves = 0;
  int diagonal_moves = 0;
  size_t expanded = 0;       // nodes taken off the open list and expanded
  size_t pushed = 0;         // open list insertions
  bool jump_points = false;  // true if a pruned search (jump points or canonical) was used
  SearchMethod method = SearchMethod::kCellByCell;

  bool ok() const { return status == PlanStatus::kOk; }
  // Euclidean (= octile) length of the cell path, in cells.
  double length_cells() const;
};

// The planner. Holds only scratch memory: one instance per thread, reused for
// every query (the first query on a grid of a new size allocates).
class AStar {
 public:
  AStar() = default;

  // Plan from start to goal on grid. Never throws; the status says why there
  // is no path.
  PlanResult Plan(const CostGrid& grid, Cell start, Cell goal, const AStarOptions& options = {});

 private:
  template <typename OpenList>
  bool Search(const CostGrid& grid, Cell start, Cell goal, const AStarOptions& options,
              OpenList& open_list, PlanResult* r);
  // 1 found, 0 no path, -1 the unfolding failed (a bug guard: Plan then
  // falls back to the cell-by-cell search).
  template <typename OpenList>
  int JumpSearch(const CostGrid& grid, Cell start, Cell goal, const AStarOptions& options,
                 OpenList& open_list, PlanResult* r);

  // Per padded cell: g (bits 0-47), arrival direction (48-50), stamp
  // (51-63: 2 * generation_ open, 2 * generation_ + 1 closed).
  std::vector<uint64_t> nodes_;
  // Jump search keeps per cell only a closed stamp (== jump_generation_),
  // 1 byte so the search's working set stays in cache; g and the arrival
  // direction travel in the open list entries and are recorded in
  // jump_record_ (g | direction << 48) when a node is closed. Open nodes are
  // not deduplicated: a node reached again is pushed again and the worse
  // entries are skipped as stale.
  std::vector<uint8_t> jump_closed_;
  std::vector<uint64_t> jump_record_;
  // Intermediate jump points expanded in place during a diagonal jump:
  // stamp, and the cheapest g | direction << 48 that passed.
  std::vector<uint8_t> jump_via_;
  std::vector<uint64_t> jump_via_record_;
  uint32_t jump_generation_ = 0;
  internal::ExactJumpSearch exact_jump_;  // weight exactly 1
  internal::CanonicalSearch canonical_;   // weight exactly 1
  internal::RadixOpenList radix_;         // monotone keys (weight <= 1)
  internal::HeapOpenList heap_;           // any keys (weight > 1)
  uint32_t generation_ = 0;
};

}  // namespace khep::planning
