// The canonical successor table (internal/canonical_moves.hpp).
#include "khep/planning/internal/canonical_moves.hpp"

namespace khep::planning::internal {

CanonicalMoves::CanonicalMoves() {
  for (int m8 = 0; m8 < 256; ++m8) {
    const unsigned m = MovesOf(static_cast<unsigned>(m8)) | CodeBit(0, 0);
    auto p = [m](int dx, int dy) { return (m >> ((dy + 1) * 3 + dx + 1)) & 1; };
    unsigned allowed = 0;  // moves into passable cells, no corner cut
    for (int k = 0; k < 9; ++k) {
      const int dx = CodeDx(k), dy = CodeDy(k);
      if (k == 4 || !p(dx, dy)) continue;
      if (dx != 0 && dy != 0 && !(p(dx, 0) && p(0, dy))) continue;
      allowed |= 1u << k;
    }
    for (int a = 0; a < 9; ++a) {
      const int dx = CodeDx(a), dy = CodeDy(a);
      unsigned want = 0;
      if (a == 4) {
        want = 0x1ef;                   // the start: everything
      } else if (dx != 0 && dy != 0) {  // diagonal: its two straights and itself
        want = CodeBit(dx, 0) | CodeBit(0, dy) | CodeBit(dx, dy);
      } else if (dx != 0) {  // straight on, plus forced sides
        want = CodeBit(dx, 0);
        for (int s = -1; s <= 1; s += 2) {
          if (!p(-dx, s) && p(0, s)) want |= CodeBit(0, s) | CodeBit(dx, s);
        }
      } else {
        want = CodeBit(0, dy);
        for (int s = -1; s <= 1; s += 2) {
          if (!p(s, -dy) && p(s, 0)) want |= CodeBit(s, 0) | CodeBit(s, dy);
        }
      }
      successors[a][m8] = static_cast<uint16_t>(want & allowed);
    }
  }
}

const CanonicalMoves& GetCanonicalMoves() {
  static const CanonicalMoves moves;
  return moves;
}

}  // namespace khep::planning::internal
