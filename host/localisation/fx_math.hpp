// Integer log2 / exp2 for the localiser's log-domain weights.
//
// Log-likelihoods and log-weights are base-2 logarithms in Q16.16 (q16_16_t:
// 65536 == one bit of information). The functions are pure, deterministic
// integer code, bit-identical on every target (x86-64 and m68k); the only
// state is a table built on first use from integer square roots.
#pragma once

#include <khep/fixed.h>

#include <cstdint>

namespace khep::localisation::fx {

// log2(x) for x >= 1 as Q16.16, within 1 LSB (the fraction comes from 16
// rounds of squaring the mantissa, Turner's bitwise logarithm). x == 0
// returns kLog2Zero.
q16_16_t Log2(uint64_t x);
constexpr q16_16_t kLog2Zero = -(1 << 30);

// 2^e for e <= 0 (Q16.16) as Q0.32, i.e. round(2^32 * 2^e), saturated to
// 0xFFFFFFFF at e == 0; e < -32 bits gives 0. Relative error below 1e-7
// (a 1025-entry table of 2^(-i/1024), linear interpolation in between).
uint32_t Exp2Neg(q16_16_t e);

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

}  // namespace khep::localisation::fx
