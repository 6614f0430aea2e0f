// Jump point scans (private to khep::planning; see astar.hpp for the
// algorithm and its sources). A straight jump along a padded row or column
// stops at the first set bit of the CostGrid's stop mask for its heading
// (a blocked cell, or a cell with a forced neighbour); the blocked ring
// guarantees a stop inside the line. Positions are padded coordinates.
#pragma once

#include <cstdint>

namespace khep::planning::internal {

// The eight moves as astar.cpp numbers them: 0-3 E, W, N, S; 4-7 NE, NW, SE, SW.
inline constexpr int kDirDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
inline constexpr int kDirDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};

// The first set bit of `line` after pos.
inline int NextStop(const uint64_t* line, int pos) {
  int k = pos >> 6;
  uint64_t w = (pos & 63) == 63 ? 0 : line[k] & (~uint64_t{0} << ((pos & 63) + 1));
  while (!w) w = line[++k];
  return (k << 6) + __builtin_ctzll(w);
}

// The last set bit of `line` before pos.
inline int PrevStop(const uint64_t* line, int pos) {
  int k = pos >> 6;
  uint64_t w = (pos & 63) == 0 ? 0 : line[k] & (~uint64_t{0} >> (64 - (pos & 63)));
  while (!w) w = line[--k];
  return (k << 6) + 63 - __builtin_clzll(w);
}

// Bit pos of a bitset line.
inline bool Bit(const uint64_t* line, int pos) { return (line[pos >> 6] >> (pos & 63)) & 1; }

}  // namespace khep::planning::internal
