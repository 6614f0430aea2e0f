// A 5 x 7 pixel bitmap font for the text of the mission picture's PNG
// (title, legend, labels): printable ASCII, drawn by hand for khep, so the
// PNG needs no font file or font library and the same text gives the same
// pixels on every machine.
#ifndef KHEP_HOST_APP_INTERNAL_BITMAP_FONT_HPP_
#define KHEP_HOST_APP_INTERNAL_BITMAP_FONT_HPP_

#include <cstdint>

namespace khep::app::internal {

constexpr int kGlyphWidth = 5;    // pixels of a glyph at scale 1
constexpr int kGlyphHeight = 7;   // rows, top first; descenders stay inside
constexpr int kGlyphAdvance = 6;  // pixels from one character to the next

// The rows of character c, top first, bit 4 the leftmost pixel. A character
// outside 32..126 shows as a hollow box.
const uint8_t* GlyphRows(char c);

}  // namespace khep::app::internal

#endif  // KHEP_HOST_APP_INTERNAL_BITMAP_FONT_HPP_
