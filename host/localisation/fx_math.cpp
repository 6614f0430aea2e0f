#include "khep/localisation/fx_math.hpp"

namespace khep::localisation::fx {

q16_16_t Log2(uint64_t x) {
  if (x == 0) return kLog2Zero;
  int n = 63;
  while (!(x >> n)) n--;
  // Mantissa in [1, 2) as Q31 in a 64-bit word.
  uint64_t m = n >= 31 ? x >> (n - 31) : x << (31 - n);
  int32_t frac = 0;
  for (int i = 0; i < 17; i++) {  // one extra bit to round with
    m = (m * m) >> 31;
    frac <<= 1;
    if (m >= (uint64_t{1} << 32)) {
      m >>= 1;
      frac |= 1;
    }
  }
  return static_cast<q16_16_t>((n << 16) + ((frac + 1) >> 1));
}

q16_16_t Log2Add(q16_16_t a, q16_16_t b) {
  if (a < b) {
    const q16_16_t t = a;
    a = b;
    b = t;
  }
  if (b <= kLog2Zero) return a;
  const uint32_t s = Exp2Neg(b - a);  // 2^(b - a) in Q32
  const q16_16_t l = Log2((uint64_t{1} << 32) + s) - (32 << 16);
  return a + l;
}

}  // namespace khep::localisation::fx
