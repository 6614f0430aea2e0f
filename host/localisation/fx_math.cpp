#include "fx_math.hpp"

#include <array>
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

namespace {
// T[i] = 2^(-i/1024) * 2^32, i = 0..1024, from the square roots
// 2^(-2^-k) (k = 1..10) multiplied together bit by bit.
const std::array<uint64_t, 1025>& Exp2Table() {
  static const std::array<uint64_t, 1025> table = [] {
    std::array<uint64_t, 1025> t{};
    uint64_t root[11];  // root[k] = 2^(-2^-k) in Q32
    root[1] = khep_isqrt64(uint64_t{1} << 63);  // sqrt(1/2) * 2^32
    for (int k = 2; k <= 10; k++) root[k] = khep_isqrt64(root[k - 1] << 32);
    for (int i = 0; i <= 1024; i++) {
      uint64_t acc = uint64_t{1} << 32;
      for (int b = 0; b < 10; b++) {
        if (i & (1 << b)) acc = (acc * root[10 - b] + (uint64_t{1} << 31)) >> 32;
      }
      t[static_cast<size_t>(i)] = i == 1024 ? (uint64_t{1} << 31) : acc;
    }
    return t;
  }();
  return table;
}
}  // namespace

uint32_t Exp2Neg(q16_16_t e) {
  if (e >= 0) return 0xFFFFFFFFu;
  if (e <= -(32 << 16)) return 0;
  const uint32_t m = static_cast<uint32_t>(-e);  // 2^(-m / 65536)
  const uint32_t ip = m >> 16;
  const uint32_t fp = m & 0xFFFFu;
  const uint32_t idx = fp >> 6;
  const uint32_t rem = fp & 63u;
  const auto& t = Exp2Table();
  const uint64_t a = t[idx], b = t[idx + 1];
  const uint64_t v = a - (((a - b) * rem + 32) >> 6);  // Q32, <= 2^32
  const uint64_t r = (v + ((uint64_t{1} << ip) >> 1)) >> ip;
  return r >= (uint64_t{1} << 32) ? 0xFFFFFFFFu : static_cast<uint32_t>(r);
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
