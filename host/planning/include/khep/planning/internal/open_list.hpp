// Open lists of the cell-by-cell search and the weighted jump search
// (astar.cpp; private to khep::planning).
//
// Both pop entries in order of f and, among equal f, last-in first-out (the
// deepest of the tied nodes first, which keeps the search on the path).
// Neither deletes: a node pushed again with a better g leaves its old entry
// behind, and the search skips entries of closed nodes (lazy deletion).
// Storage grows to the largest query and is then reused.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "khep/planning/internal/radix_heap.hpp"

namespace khep::planning::internal {

struct OpenEntry {
  uint64_t f;
  uint32_t index;  // padded cell index; jump search keeps the direction of
                   // arrival in bits 29-31 (indices stay below 2^22)
  uint32_t xy;     // padded cell coordinates, x | y << 16
};

// The open list of monotone keys (weight <= 1).
using RadixOpenList = RadixHeap<OpenEntry>;

// Binary heap on f plus a LIFO of entries whose f equals the f being
// expanded, for keys that need not be monotone (weighted heuristic). The
// LIFO is served only while the heap holds nothing smaller.
class HeapOpenList {
 public:
  void Clear() {
    heap_.clear();
    same_f_.clear();
    f_cur_ = 0;
  }
  bool Empty() const { return heap_.empty() && same_f_.empty(); }
  void Push(const OpenEntry& e) {
    if (e.f == f_cur_) {
      same_f_.push_back(e);
    } else {
      heap_.push_back(e);
      std::push_heap(heap_.begin(), heap_.end(), Worse);
    }
  }
  OpenEntry Pop() {
    if (!same_f_.empty() && (heap_.empty() || heap_.front().f >= f_cur_)) {
      const OpenEntry e = same_f_.back();
      same_f_.pop_back();
      return e;
    }
    std::pop_heap(heap_.begin(), heap_.end(), Worse);
    const OpenEntry e = heap_.back();
    heap_.pop_back();
    f_cur_ = e.f;
    return e;
  }

 private:
  static bool Worse(const OpenEntry& a, const OpenEntry& b) { return a.f > b.f; }
  std::vector<OpenEntry> heap_;
  std::vector<OpenEntry> same_f_;
  uint64_t f_cur_ = 0;
};

}  // namespace khep::planning::internal
