// Seeded pseudo-random numbers for the particle filter: the same seed gives
// the same stream on every target, so the same inputs give bit-identical
// particles on x86-64 and on m68k.
//
// Generator: xoshiro128** 1.0 (Blackman and Vigna, "Scrambled linear
// pseudorandom number generators", ACM TOMS 47(4), 2021), chosen for its
// 32-bit-only operations (fast on the CPU32 too), seeded through splitmix64.
// Own implementation from the paper's description.
#pragma once

#include <khep/fixed.h>

#include <cstdint>

namespace khep::localisation {

constexpr int kNormalTableBits = 12;
constexpr int kNormalTableSize = 1 << kNormalTableBits;
const q16_16_t* NormalTable();

class Rng {
 public:
  explicit Rng(uint64_t seed = 1) : normal_(NormalTable()) { Seed(seed); }
  void Seed(uint64_t seed);

  // Next 32 uniform bits.
  uint32_t Next() {
    const uint32_t result = Rotl(s_[1] * 5u, 7) * 9u;
    const uint32_t t = s_[1] << 9;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 11);
    return result;
  }
  // 64 uniform bits (two draws, high word first).
  uint64_t Next64() {
    const uint64_t hi = Next();
    return (hi << 32) | Next();
  }
  // Uniform integer in [0, n), n >= 1, without modulo bias (Lemire,
  // "Fast random integer generation in an interval", ACM TOMACS 29(1), 2019).
  uint32_t Below(uint32_t n);
  // Uniform in [0, n) for 64-bit n >= 1 (multiply-high of 64 random bits;
  // bias below n / 2^64).
  uint64_t Below64(uint64_t n);

  // A standard normal deviate as Q16.16, from a 4096-entry inverse-CDF
  // table with linear interpolation (one draw each). Unit variance by
  // construction; the tails are cut at about +-3.5 sigma.
  q16_16_t Normal() {
    // 28 bits: 12 of index, 16 of fraction; position relative to the
    // midpoints, which sit at i + 0.5. Inline: three per particle per update.
    const uint32_t p = (Next() >> 4);
    const int32_t q = static_cast<int32_t>(p) - 0x8000;  // Q16 position - 0.5
    if (q < 0) return normal_[0];
    const int32_t i = q >> 16;
    if (i >= kNormalTableSize - 1) return normal_[kNormalTableSize - 1];
    const int32_t f = q & 0xFFFF;
    const int32_t a = normal_[i], b = normal_[i + 1];
    return a + static_cast<int32_t>((static_cast<int64_t>(b - a) * f) >> 16);
  }

  // Raw state, for hashing and snapshots.
  const uint32_t* state() const { return s_; }

 private:
  static uint32_t Rotl(uint32_t x, int k) { return (x << k) | (x >> (32 - k)); }
  const q16_16_t* normal_;  // NormalTable()
  uint32_t s_[4];
};

// NormalTable() (declared above, exposed for tests): kNormalTableSize
// values of the inverse normal CDF at (i + 0.5) / size, scaled so that
// sampling with interpolation has unit variance, Q16.16. Built once from
// integer code.

}  // namespace khep::localisation
