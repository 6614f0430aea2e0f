// Open lists for the planner (private to khep::planning).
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

namespace khep::planning::internal {

struct OpenEntry {
  uint64_t f;
  uint32_t index;  // padded cell index; jump search keeps the direction of
                   // arrival in bits 29-31 (indices stay below 2^22)
  uint32_t xy;     // padded cell coordinates, x | y << 16
};

// Radix heap (Ahuja, Mehlhorn, Orlin and Tarjan, "Faster algorithms for the
// shortest path problem", JACM 37(2), 1990) in its common 64-bucket form:
// bucket i > 0 holds keys whose highest bit differing from the last popped
// key is bit i - 1; bucket 0 holds keys equal to it. Valid only for monotone
// keys (no push below the last pop), which A* guarantees with a consistent
// heuristic; a smaller key is treated as equal to the last one.
class RadixOpenList {
 public:
  void Clear() {
    for (auto& b : buckets_) b.clear();
    last_ = 0;
    size_ = 0;
  }
  bool Empty() const { return size_ == 0; }
  void Push(const OpenEntry& e, uint64_t /*parent_f*/ = 0) {
    buckets_[Bucket(e.f)].push_back(e);
    ++size_;
  }
  // Precondition: !Empty().
  OpenEntry Pop() {
    if (buckets_[0].empty()) {
      int i = 1;
      while (buckets_[i].empty()) ++i;
      std::vector<OpenEntry>& b = buckets_[i];
      uint64_t m = b[0].f;
      for (const OpenEntry& e : b) m = std::min(m, e.f);
      last_ = m;
      for (const OpenEntry& e : b) buckets_[Bucket(e.f)].push_back(e);
      b.clear();
    }
    const OpenEntry e = buckets_[0].back();
    buckets_[0].pop_back();
    --size_;
    return e;
  }

 private:
  int Bucket(uint64_t f) const {
    return f <= last_ ? 0 : 64 - __builtin_clzll(f ^ last_);
  }
  std::vector<OpenEntry> buckets_[65];
  uint64_t last_ = 0;
  size_t size_ = 0;
};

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
  void Push(const OpenEntry& e, uint64_t /*parent_f*/ = 0) {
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
