// Integer log2 / exp2 for the localiser's log-domain weights.
//
// Log-likelihoods and log-weights are base-2 logarithms in Q16.16 (q16_16_t:
// 65536 == one bit of information). The functions are pure, deterministic
// integer code, bit-identical on every target (x86-64 and m68k); the only
// state is a table built on first use from integer square roots.
#pragma once

#include <khep/fixed.h>

#include <cstdint>
#include <vector>

namespace khep::localisation::fx {

// log2(x) for x >= 1 as Q16.16, within 1 LSB (the fraction comes from 16
// rounds of squaring the mantissa, Turner's bitwise logarithm). x == 0
// returns kLog2Zero.
q16_16_t Log2(uint64_t x);
constexpr q16_16_t kLog2Zero = -(1 << 30);

// log2(p / 2^32) as Q16.16 for a probability p in Q0.32 (1 <= p <= 2^32;
// 0 counts as 1, the smallest probability Q0.32 holds).
inline q16_16_t Log2Prob32(uint64_t p) { return Log2(p == 0 ? 1 : p) - (32 << 16); }

namespace detail {
// Floor square root, the same digit-by-digit method as khep_isqrt64, usable
// at compile time.
constexpr uint64_t Isqrt64(uint64_t v) {
  uint64_t res = 0, bit = uint64_t{1} << 62;
  while (bit > v) bit >>= 2;
  while (bit != 0) {
    if (v >= res + bit) {
      v -= res + bit;
      res = (res >> 1) + bit;
    } else {
      res >>= 1;
    }
    bit >>= 2;
  }
  return res;
}
// T[i] = 2^(-i/1024) * 2^32, i = 0..1024, from the square roots
// 2^(-2^-k) (k = 1..10) multiplied together bit by bit; built by the
// compiler, so the inline Exp2Neg needs no initialisation guard.
struct Exp2Table {
  uint64_t v[1025];
};
constexpr Exp2Table MakeExp2Table() {
  Exp2Table t{};
  uint64_t root[11] = {};                // root[k] = 2^(-2^-k) in Q32
  root[1] = Isqrt64(uint64_t{1} << 63);  // sqrt(1/2) * 2^32
  for (int k = 2; k <= 10; k++) root[k] = Isqrt64(root[k - 1] << 32);
  for (int i = 0; i <= 1024; i++) {
    uint64_t acc = uint64_t{1} << 32;
    for (int b = 0; b < 10; b++) {
      if (i & (1 << b)) acc = (acc * root[10 - b] + (uint64_t{1} << 31)) >> 32;
    }
    t.v[i] = i == 1024 ? (uint64_t{1} << 31) : acc;
  }
  return t;
}
inline constexpr Exp2Table kExp2Table = MakeExp2Table();
}  // namespace detail

// 2^e for e <= 0 (Q16.16) as Q0.32, i.e. round(2^32 * 2^e), saturated to
// 0xFFFFFFFF at e == 0; e < -32 bits gives 0. Relative error below 1e-7
// (a 1025-entry table of 2^(-i/1024), linear interpolation in between).
// Inline: the weights call it once or twice per particle per update.
inline uint32_t Exp2Neg(q16_16_t e) {
  if (e >= 0) return 0xFFFFFFFFu;
  if (e <= -(32 << 16)) return 0;
  const uint32_t m = static_cast<uint32_t>(-e);  // 2^(-m / 65536)
  const uint32_t ip = m >> 16;
  const uint32_t fp = m & 0xFFFFu;
  const uint32_t idx = fp >> 6;
  const uint32_t rem = fp & 63u;
  const uint64_t a = detail::kExp2Table.v[idx], b = detail::kExp2Table.v[idx + 1];
  const uint64_t v = a - (((a - b) * rem + 32) >> 6);  // Q32, <= 2^32
  const uint64_t r = (v + ((uint64_t{1} << ip) >> 1)) >> ip;
  return r >= (uint64_t{1} << 32) ? 0xFFFFFFFFu : static_cast<uint32_t>(r);
}

// log2(2^a + 2^b) for Q16.16 logs (log-sum-exp), within 2 LSB; kLog2Zero
// acts as log2(0).
q16_16_t Log2Add(q16_16_t a, q16_16_t b);

// Constants as Q16.16, rounded: log2(e), log2(sqrt(2 pi)).
constexpr q16_16_t kLog2E = 94548;
constexpr q16_16_t kLog2Sqrt2Pi = 86884;

// Rounded a * b / 2^s for 64-bit operands whose product fits (no checks).
inline int64_t MulShiftRound(int64_t a, int64_t b, int s) {
  const int64_t p = a * b;
  const int64_t h = int64_t{1} << (s - 1);
  return p >= 0 ? (p + h) >> s : -((-p + h) >> s);
}

// Cosine and sine in Q14, rounded, of the 4096 headings an angle32 >> 20
// indexes (a full turn in 4096 steps): the ray tables' lookups.
void TrigTablesQ14(std::vector<int16_t>* cos_q14, std::vector<int16_t>* sin_q14);

}  // namespace khep::localisation::fx
