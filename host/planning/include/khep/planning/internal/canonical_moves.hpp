// The canonical successor rule of canonical A* (private to khep::planning):
// which moves a cell expands, given the move that reached it and which of
// its 8 neighbours are passable. Shared by the search (canonical_search.cpp)
// and by CostGrid's dead-end bits (costmap.hpp), which must agree with it.
#pragma once

#include <cstdint>

namespace khep::planning::internal {

// Neighbour code of the move (dx, dy): (dy + 1) * 3 + dx + 1; 4 = none (the
// start, expanded in every direction). Bit k of a move mask is the move with
// code k. Neighbour masks (CostGrid::neighbour_masks(), low byte) leave out
// the centre: bit b is code b + (b >= 4).
constexpr int CodeDx(int k) { return k % 3 - 1; }
constexpr int CodeDy(int k) { return k / 3 - 1; }
constexpr unsigned CodeBit(int dx, int dy) { return 1u << ((dy + 1) * 3 + dx + 1); }
// An 8-bit neighbour mask as a move mask (bit 4 clear).
constexpr unsigned MovesOf(unsigned mask8) { return (mask8 & 0x0fu) | (mask8 & 0xf0u) << 1; }

// successors[arrival code][neighbour mask] -> the moves to expand: the
// natural and forced neighbours of jump point search without corner cutting
// (Harabor and Grastien 2014), restricted to passable cells and to diagonals
// whose two side cells are passable. Arrival 4 (the start) expands all.
struct CanonicalMoves {
  uint16_t successors[9][256];
  CanonicalMoves();
};
const CanonicalMoves& GetCanonicalMoves();

}  // namespace khep::planning::internal
