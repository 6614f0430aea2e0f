// Jump point scans over a CostGrid's passability bitsets (private to
// khep::planning; see astar.hpp for the algorithm and its sources).
//
// A scan walks one padded row (or column) `line` from position pos, away
// from pos in direction +1 or -1, with `side_a` and `side_b` the rows (or
// columns) on either side. It stops at the first position p that is blocked
// in line, or where a side becomes free right after being blocked behind p
// (side[p] free, side[p - dir] blocked: p has a forced neighbour), whichever
// comes first. Positions are padded coordinates; the blocked ring guarantees
// a stop inside the line.
#pragma once

#include <cstdint>

namespace khep::planning::internal {

struct ScanStop {
  int pos;    // the stopping position
  bool jump;  // true: pos is passable with a forced neighbour; false: blocked
};

inline ScanStop ScanForward(const uint64_t* line, const uint64_t* side_a,
                            const uint64_t* side_b, int pos) {
  int k = pos >> 6;
  uint64_t mask = (pos & 63) == 63 ? 0 : ~uint64_t{0} << ((pos & 63) + 1);
  uint64_t carry_a = k > 0 ? side_a[k - 1] >> 63 : 0;
  uint64_t carry_b = k > 0 ? side_b[k - 1] >> 63 : 0;
  for (;; ++k) {
    const uint64_t a = side_a[k], b = side_b[k], l = line[k];
    const uint64_t forced = (a & ~(a << 1 | carry_a)) | (b & ~(b << 1 | carry_b));
    const uint64_t stop = (forced | ~l) & mask;
    if (stop) {
      const int bit = __builtin_ctzll(stop);
      return {(k << 6) + bit, ((l >> bit) & 1) != 0};
    }
    mask = ~uint64_t{0};
    carry_a = a >> 63;
    carry_b = b >> 63;
  }
}

inline ScanStop ScanBackward(const uint64_t* line, const uint64_t* side_a,
                             const uint64_t* side_b, int pos, int nwords) {
  int k = pos >> 6;
  uint64_t mask = (pos & 63) == 0 ? 0 : ~uint64_t{0} >> (64 - (pos & 63));
  uint64_t carry_a = k + 1 < nwords ? side_a[k + 1] << 63 : 0;
  uint64_t carry_b = k + 1 < nwords ? side_b[k + 1] << 63 : 0;
  for (;; --k) {
    const uint64_t a = side_a[k], b = side_b[k], l = line[k];
    const uint64_t forced = (a & ~(a >> 1 | carry_a)) | (b & ~(b >> 1 | carry_b));
    const uint64_t stop = (forced | ~l) & mask;
    if (stop) {
      const int bit = 63 - __builtin_clzll(stop);
      return {(k << 6) + bit, ((l >> bit) & 1) != 0};
    }
    mask = ~uint64_t{0};
    carry_a = a << 63;
    carry_b = b << 63;
  }
}

// Passability of padded cell (x, y) from the row bitsets.
inline bool Passable(const uint64_t* rows, int row_words, int x, int y) {
  return (rows[static_cast<long>(y) * row_words + (x >> 6)] >> (x & 63)) & 1;
}

}  // namespace khep::planning::internal
