// Open list keyed by the octile f lattice (private to khep::planning; used by
// the exact jump point search, jump_search.cpp).
//
// Why a lattice: with unit cell costs and the unweighted octile heuristic,
// every move's reduced cost c(m) + h(to) - h(from) is one of 0, U, V, U + V,
// 2U + V, 2U + 2V, where U = 2S - D and V = 2D - 2S (S, D the straight and
// diagonal move costs): h = S (max - min) + D min of the per-axis distances
// to the goal, and a move changes max - min by an amount of the same parity
// as its straight count. So f(n) - f(start) = i U + j V with integers
// i, j >= 0, and A* pops in order of i U + j V. Nodes of one (i, j) share
// their exact f; the list keeps one LIFO bucket per lattice point (newest
// first among equal f, as the other open lists) and a small binary heap of
// the non-empty points, so a push or pop costs a vector append / removal and
// the heap work is per distinct f, not per node. U / V is a Pell-convergent
// approximation of sqrt(2) (astar.hpp), so distinct points have distinct f.
//
// Points with f excess >= kSpill (i or j could leave the 2-D index) go to a
// radix heap keyed by the excess instead. Pops are monotone, so every
// lattice entry (excess < kSpill) comes before every spilled one, and a push
// below the last pop never happens; the two never interleave.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "khep/planning/internal/radix_heap.hpp"

namespace khep::planning::internal {

// One open node of the jump search: the padded cell index with the arrival
// direction in bits 28-31, and the index of its parent's closed record.
struct JumpEntry {
  uint32_t word;
  uint32_t parent;
};

class LatticeOpenList {
 public:
  static constexpr uint64_t kS = 2744210, kD = 3880899;  // astar.hpp's costs
  static constexpr uint64_t kU = 2 * kS - kD, kV = 2 * kD - 2 * kS;
  static constexpr uint32_t kSide = 512;  // lattice index is kSide x kSide
  static constexpr uint64_t kSpill = kSide * (kU < kV ? kU : kV);

  void Clear() {
    if (head_.empty()) head_.assign(static_cast<size_t>(kSide) * kSide, kNone);
    for (uint32_t p : touched_) head_[p] = kNone;
    touched_.clear();
    nodes_.clear();
    heap_.clear();
    spill_.Clear();
    cur_ = kNone;
    cur_head_ = kNone;
  }
  bool Empty() const { return cur_head_ == kNone && heap_.empty() && spill_.Empty(); }

  // Push at lattice point (i, j), i.e. f excess i U + j V.
  void Push(uint32_t i, uint32_t j, JumpEntry e) {
    const uint64_t excess = i * kU + j * kV;
    if (excess >= kSpill) {
      spill_.Push(Spilled{excess, e, i, j});
      return;
    }
    const uint32_t point = i * kSide + j;
    const uint32_t node = static_cast<uint32_t>(nodes_.size());
    if (point == cur_) {  // the point being popped: its list is cur_head_
      nodes_.push_back(Node{e, cur_head_});
      cur_head_ = node;
      return;
    }
    uint32_t& head = head_[point];
    if (head == kNone) {  // first entry at this point: schedule it
      touched_.push_back(point);
      heap_.push_back({excess, point});
      std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
    }
    nodes_.push_back(Node{e, head});
    head = node;
  }

  // Precondition: !Empty(). *i, *j: the popped entry's lattice point.
  JumpEntry Pop(uint32_t* i, uint32_t* j) {
    if (cur_head_ == kNone) {
      if (heap_.empty()) {
        const Spilled s = spill_.Pop();
        *i = s.i;
        *j = s.j;
        return s.e;
      }
      std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
      cur_ = heap_.back().second;
      heap_.pop_back();
      cur_head_ = head_[cur_];
      cur_i_ = cur_ / kSide;
      cur_j_ = cur_ % kSide;
    }
    const Node& n = nodes_[cur_head_];
    cur_head_ = n.next;
    *i = cur_i_;
    *j = cur_j_;
    return n.e;
  }

 private:
  static constexpr uint32_t kNone = 0xffffffffu;
  struct Node {
    JumpEntry e;
    uint32_t next;  // next older entry at the same point, kNone at the end
  };
  struct Spilled {
    uint64_t f;  // excess
    JumpEntry e;
    uint32_t i, j;
  };
  // Per lattice point, its newest entry (LIFO lists threaded through
  // nodes_, which only grows during a query). head_ of a point already
  // popped is stale, so the point being popped keeps its list in cur_head_.
  std::vector<uint32_t> head_;
  std::vector<Node> nodes_;
  std::vector<uint32_t> touched_;
  std::vector<std::pair<uint64_t, uint32_t>> heap_;  // (excess, point), min first
  RadixHeap<Spilled> spill_;
  uint32_t cur_ = kNone, cur_head_ = kNone;
  uint32_t cur_i_ = 0, cur_j_ = 0;
};

}  // namespace khep::planning::internal
