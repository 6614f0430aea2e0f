#include "khep/localisation/fx_math.hpp"

#include <cstddef>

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

void TrigTablesQ14(std::vector<int16_t>* cos_q14, std::vector<int16_t>* sin_q14) {
  cos_q14->resize(4096);
  sin_q14->resize(4096);
  for (int i = 0; i < 4096; i++) {
    const uint32_t a = static_cast<uint32_t>(i) << 20;
    (*cos_q14)[static_cast<std::size_t>(i)] =
        static_cast<int16_t>((angle32_cos(a) + (1 << 15)) >> 16);
    (*sin_q14)[static_cast<std::size_t>(i)] =
        static_cast<int16_t>((angle32_sin(a) + (1 << 15)) >> 16);
  }
}

}  // namespace khep::localisation::fx
