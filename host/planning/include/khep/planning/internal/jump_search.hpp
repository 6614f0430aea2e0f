// Exact jump point search for unit cell costs and heuristic weight 1
// (private to khep::planning; AStar::Plan calls it, astar.hpp describes the
// algorithm and jump_search.cpp the implementation choices).
#pragma once

#include <cstdint>
#include <vector>

#include "khep/planning/costmap.hpp"
#include "khep/planning/internal/lattice_queue.hpp"

namespace khep::planning {
struct PlanResult;
}

namespace khep::planning::internal {

class ExactJumpSearch {
 public:
  // 1 found (r->cells, cost, move counts, expanded, pushed filled), 0 no
  // path, -1 the unfolding failed (a bug guard: the caller falls back).
  // start and goal are in-grid, passable cells.
  int Run(const CostGrid& grid, Cell start, Cell goal, PlanResult* r);

 private:
  template <int DX>
  int JumpX(int x, int y) const;
  template <int DY>
  int JumpY(int x, int y) const;
  template <int DX>
  void StraightX(int x, int y);
  template <int DY>
  void StraightY(int x, int y);
  template <int DX, int DY>
  void Diagonal(int x, int y);
  template <int DX>
  void ArrivedX(int x, int y);
  template <int DY>
  void ArrivedY(int x, int y);
  void Relax(int x, int y, int dir, uint32_t straight, uint32_t diagonal);
  bool Passable(int x, int y) const { return (rows_[y * rw_ + (x >> 6)] >> (x & 63)) & 1; }
  bool Closed(int x, int y) const { return (closed_[y * rw_ + (x >> 6)] >> (x & 63)) & 1; }
  int Unfold(const CostGrid& grid, uint32_t goal_record, PlanResult* r) const;

  // Closed cells, one bit each, in the CostGrid's row bitset layout.
  std::vector<uint64_t> closed_;
  // One record per expanded node, in expansion order: its entry (cell and
  // arrival direction, index of the parent's record). The path is unfolded
  // from these; nothing per cell beyond the closed bit.
  std::vector<JumpEntry> records_;
  LatticeOpenList open_;

  // Per query.
  const uint64_t* rows_ = nullptr;
  const uint64_t* cols_ = nullptr;
  const uint64_t* stop_e_ = nullptr;
  const uint64_t* stop_w_ = nullptr;
  const uint64_t* stop_n_ = nullptr;
  const uint64_t* stop_s_ = nullptr;
  int rw_ = 0, cw_ = 0, stride_ = 0;
  int gx_ = 0, gy_ = 0;  // padded goal
  // The start's heuristic in lattice form: h = S * a0 + D * b0.
  int64_t a0_ = 0, b0_ = 0;
  // The node being expanded: its g as move counts, its record.
  int64_t cur_s_ = 0, cur_d_ = 0;
  uint32_t cur_record_ = 0;
  size_t pushed_ = 0;
};

}  // namespace khep::planning::internal
