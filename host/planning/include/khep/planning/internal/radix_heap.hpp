// Radix heap for the planner's open lists (private to khep::planning).
//
// Ahuja, Mehlhorn, Orlin and Tarjan, "Faster algorithms for the shortest
// path problem", JACM 37(2), 1990, in its common 64-bucket form: bucket
// i > 0 holds keys whose highest bit differing from the last popped key is
// bit i - 1; bucket 0 holds keys equal to it. A push is a vector append; a
// pop from an empty bucket 0 redistributes the lowest non-empty bucket,
// and every entry moves down at most 64 times in its life.
//
// Valid only for monotone keys (no push below the last pop), which A*
// guarantees with a consistent heuristic; a smaller key is treated as equal
// to the last one. Among equal keys the newest comes out first (the deepest
// of the tied nodes, which keeps the search on the path). Storage grows to
// the largest query and is reused after Clear().
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace khep::planning::internal {

// Entry: any copyable type with a uint64_t member `f`, the key.
template <typename Entry>
class RadixHeap {
 public:
  void Clear() {
    for (auto& b : buckets_) b.clear();
    last_ = 0;
    size_ = 0;
  }
  bool Empty() const { return size_ == 0; }
  // Precondition: e.f >= the key of the last Pop() (since Clear()).
  void Push(const Entry& e) {
    buckets_[Bucket(e.f)].push_back(e);
    ++size_;
  }
  // The entry of least f, the newest of those. Precondition: !Empty().
  Entry Pop() {
    if (buckets_[0].empty()) {
      int i = 1;
      while (buckets_[i].empty()) ++i;
      std::vector<Entry>& b = buckets_[i];
      uint64_t m = b[0].f;
      for (const Entry& e : b) m = std::min(m, e.f);
      last_ = m;
      for (const Entry& e : b) buckets_[Bucket(e.f)].push_back(e);
      b.clear();
    }
    const Entry e = buckets_[0].back();
    buckets_[0].pop_back();
    --size_;
    return e;
  }

 private:
  int Bucket(uint64_t f) const { return f <= last_ ? 0 : 64 - __builtin_clzll(f ^ last_); }
  std::vector<Entry> buckets_[65];
  uint64_t last_ = 0;
  size_t size_ = 0;
};

}  // namespace khep::planning::internal
