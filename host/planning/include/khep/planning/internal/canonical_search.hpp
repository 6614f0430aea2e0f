// Canonical A* for unit cell costs and heuristic weight 1 (private to
// khep::planning; AStar::Plan calls it, canonical_search.cpp describes it).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "khep/planning/costmap.hpp"
#include "khep/planning/internal/lattice_queue.hpp"
#include "khep/planning/internal/radix_heap.hpp"

namespace khep::planning {
struct PlanResult;
}

namespace khep::planning::internal {

class CanonicalSearch {
 public:
  // 1 found (r->cells, cost, move counts, expanded, pushed filled), 0 no
  // path, -1 the path check failed (a bug guard: the caller falls back).
  // start and goal are in-grid, passable cells.
  int Run(const CostGrid& grid, Cell start, Cell goal, PlanResult* r);

 private:
  struct Node {
    uint32_t entry;  // padded cell index | neighbour code of the move << 28
    uint32_t next;   // next older node at the same lattice point
  };
  struct Spilled {
    uint64_t f;  // f excess
    uint32_t entry;
    uint32_t i, j;
  };
  // Per padded column, |x - gx| * 256 + the x sign term of the region index
  // (canonical_search.cpp); per row |y - gy| * 256 - the y sign term. Per
  // query.
  std::vector<int32_t> col_, row_;
  std::vector<uint8_t> region_e_;  // clamped |dx| - |dy| term, offset by span
  std::vector<uint64_t> closed_;   // one bit per padded cell (flat)
  std::vector<uint8_t> arrival_;   // per padded cell, set when closed
  std::vector<uint32_t> head_;     // lattice point -> newest node, or none
  std::vector<uint32_t> touched_;  // points whose head_ is set
  std::vector<Node> nodes_;
  std::vector<std::pair<uint64_t, uint32_t>> heap_;  // (excess, point)
  RadixHeap<Spilled> spill_;
};

}  // namespace khep::planning::internal
