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

// Monotone open list for searches whose keys grow by few distinct amounts:
// one FIFO ring per increment delta = f(child) - f(parent). Parents leave
// in nondecreasing f, so each ring receives, and keeps, its keys in sorted
// order, and the minimum is the least of the ring fronts. This is the
// multi-queue idea of Dial-style shortest path codes for graphs with few
// distinct edge lengths (e.g. Dinitz 1978), applied to reduced costs: on a
// uniform grid with the octile heuristic a single move changes f by one of
// six amounts, a jump by one of a few dozen. kRings rings are assigned to
// deltas as they appear (a ring is reassigned once empty); anything else
// goes to a binary heap. Ring 0 holds delta 0 (f unchanged) and is served
// newest first among equal f. Valid only for monotone keys (consistent
// heuristic): Push must never get a key below the last one popped.
class FifoOpenList {
 public:
  static constexpr int kRings = 16;

  void Clear() {
    for (int i = 0; i < kRings; ++i) {
      ring_[i].Clear();
      head_f_[i] = kEmpty;
    }
    for (int i = 1; i < kRings; ++i) delta_[i] = kEmpty;
    delta_[0] = 0;
    heap_.clear();
    size_ = 0;
    last_f_ = 0;
  }
  bool Empty() const { return size_ == 0; }
  // e.f - parent_f is the delta; parent_f is the key of the entry being
  // expanded (or e.f for the first push).
  void Push(const OpenEntry& e, uint64_t parent_f) {
    ++size_;
    const uint64_t delta = e.f - parent_f;
    int spare = -1;
    for (int i = 0; i < kRings; ++i) {
      if (delta_[i] == delta) {
        PushRing(i, e);
        return;
      }
      if (spare < 0 && i > 0 && ring_[i].Empty()) spare = i;
    }
    if (spare > 0) {
      delta_[spare] = delta;
      PushRing(spare, e);
      return;
    }
    heap_.push_back(e);
    std::push_heap(heap_.begin(), heap_.end(), Worse);
  }
  // Precondition: !Empty().
  OpenEntry Pop() {
    --size_;
    if (!ring_[0].Empty() && ring_[0].Back().f == last_f_) return PopBack0();
    int best = 0;
    uint64_t best_f = head_f_[0];
    for (int i = 1; i < kRings; ++i) {
      const bool less = head_f_[i] < best_f;
      best = less ? i : best;
      best_f = less ? head_f_[i] : best_f;
    }
    if (!heap_.empty() && heap_.front().f < best_f) {
      std::pop_heap(heap_.begin(), heap_.end(), Worse);
      const OpenEntry e = heap_.back();
      heap_.pop_back();
      last_f_ = e.f;
      return e;
    }
    last_f_ = best_f;
    if (!ring_[0].Empty() && ring_[0].Back().f == best_f) return PopBack0();
    const OpenEntry e = ring_[best].PopFront();
    head_f_[best] = ring_[best].Empty() ? kEmpty : ring_[best].Front().f;
    return e;
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t{0};
  static bool Worse(const OpenEntry& a, const OpenEntry& b) { return a.f > b.f; }

  // A growable power-of-two ring buffer.
  class Ring {
   public:
    bool Empty() const { return head_ == tail_; }
    const OpenEntry& Front() const { return buf_[head_ & mask_]; }
    const OpenEntry& Back() const { return buf_[(tail_ - 1) & mask_]; }
    void Clear() { head_ = tail_ = 0; }
    void PushBack(const OpenEntry& e) {
      if (tail_ - head_ == buf_.size()) Grow();
      buf_[tail_++ & mask_] = e;
    }
    OpenEntry PopFront() { return buf_[head_++ & mask_]; }
    OpenEntry PopBack() { return buf_[--tail_ & mask_]; }

   private:
    void Grow() {
      std::vector<OpenEntry> bigger(buf_.empty() ? 256 : 2 * buf_.size());
      for (size_t i = head_; i != tail_; ++i) bigger[i - head_] = buf_[i & mask_];
      tail_ -= head_;
      head_ = 0;
      buf_.swap(bigger);
      mask_ = buf_.size() - 1;
    }
    std::vector<OpenEntry> buf_;
    size_t head_ = 0, tail_ = 0, mask_ = 0;
  };

  void PushRing(int i, const OpenEntry& e) {
    if (ring_[i].Empty()) head_f_[i] = e.f;
    ring_[i].PushBack(e);
  }
  OpenEntry PopBack0() {
    const OpenEntry e = ring_[0].PopBack();
    head_f_[0] = ring_[0].Empty() ? kEmpty : ring_[0].Front().f;
    return e;
  }

  Ring ring_[kRings];
  uint64_t head_f_[kRings];  // front key of each ring, kEmpty when empty
  uint64_t delta_[kRings];   // the delta each ring holds, kEmpty if none
  std::vector<OpenEntry> heap_;
  size_t size_ = 0;
  uint64_t last_f_ = 0;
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
