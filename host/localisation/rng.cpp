#include "khep/localisation/rng.hpp"

#include <array>
#include <cstddef>
#include <vector>

#include "khep/localisation/fx_math.hpp"

namespace khep::localisation {

void Rng::Seed(uint64_t seed) {
  // splitmix64 (Steele, Lea and Flood, OOPSLA 2014) spreads any seed.
  uint64_t z = seed;
  for (int i = 0; i < 2; i++) {
    z += 0x9E3779B97F4A7C15ull;
    uint64_t x = z;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    x ^= x >> 31;
    s_[2 * i] = static_cast<uint32_t>(x >> 32);
    s_[2 * i + 1] = static_cast<uint32_t>(x);
  }
  if ((s_[0] | s_[1] | s_[2] | s_[3]) == 0) s_[0] = 1;  // the one forbidden state
}

uint32_t Rng::Below(uint32_t n) {
  uint64_t m = static_cast<uint64_t>(Next()) * n;
  uint32_t low = static_cast<uint32_t>(m);
  if (low < n) {
    const uint32_t threshold = (0u - n) % n;
    while (low < threshold) {
      m = static_cast<uint64_t>(Next()) * n;
      low = static_cast<uint32_t>(m);
    }
  }
  return static_cast<uint32_t>(m >> 32);
}

uint64_t Rng::Below64(uint64_t n) {
  const uint64_t r = Next64();
  // High 64 bits of r * n from 32-bit halves (no 128-bit type on m68k).
  const uint64_t r_hi = r >> 32, r_lo = r & 0xFFFFFFFFu;
  const uint64_t n_hi = n >> 32, n_lo = n & 0xFFFFFFFFu;
  const uint64_t lo_lo = r_lo * n_lo, hi_lo = r_hi * n_lo, lo_hi = r_lo * n_hi;
  const uint64_t cross = (lo_lo >> 32) + (hi_lo & 0xFFFFFFFFu) + (lo_hi & 0xFFFFFFFFu);
  return r_hi * n_hi + (hi_lo >> 32) + (lo_hi >> 32) + (cross >> 32);
}

namespace {

// Build the inverse normal CDF table with integer arithmetic only:
// 1. the density e^(-z^2/2) = 2^(-z^2 log2(e) / 2) on a grid of step 2^-10
//    up to z = 8, integrated by the trapezoid rule and scaled so that the
//    half-line holds exactly one half;
// 2. each table value found by linear interpolation in that CDF;
// 3. a final scale so the interpolated sampling distribution has unit
//    variance (it makes up for the cut tails).
std::vector<q16_16_t> BuildNormalTable() {
  constexpr int kStepsPerUnit = 1024;
  constexpr int kSteps = 8 * kStepsPerUnit;
  std::vector<uint64_t> cdf(kSteps + 1);  // integral from 0, arbitrary units
  uint32_t prev = 0xFFFFFFFFu;
  cdf[0] = 0;
  for (int j = 1; j <= kSteps; j++) {
    // z = j / 1024; exponent -z^2 log2(e) / 2 in Q16.16.
    const int64_t z_q16 = static_cast<int64_t>(j) << 6;
    const int64_t z2_q16 = (z_q16 * z_q16) >> 16;
    const int64_t e = -((z2_q16 * fx::kLog2E) >> 17);
    const uint32_t d = e < -(40 << 16) ? 0 : fx::Exp2Neg(static_cast<q16_16_t>(e));
    cdf[static_cast<size_t>(j)] = cdf[static_cast<size_t>(j) - 1] + prev / 2 + d / 2;
    prev = d;
  }
  const uint64_t half = cdf[kSteps];  // the area of the half-line
  std::vector<q16_16_t> t(kNormalTableSize);
  const int h = kNormalTableSize / 2;
  int j = 0;
  for (int i = 0; i < h; i++) {
    // Upper half: u = 0.5 + (i + 0.5) / size, i.e. the CDF from 0 must reach
    // half * (2i + 1) / h / 2 ... as a fraction of the half-line area.
    const uint64_t target =
        (half * static_cast<uint64_t>(2 * i + 1)) / static_cast<uint64_t>(2 * h);
    while (cdf[static_cast<size_t>(j) + 1] < target) j++;
    const uint64_t lo = cdf[static_cast<size_t>(j)], hi = cdf[static_cast<size_t>(j) + 1];
    const int64_t frac_q16 = hi > lo ? static_cast<int64_t>(((target - lo) << 16) / (hi - lo)) : 0;
    const int64_t z_q16 = (static_cast<int64_t>(j) << 6) + (frac_q16 >> 10);
    t[static_cast<size_t>(h + i)] = static_cast<q16_16_t>(z_q16);
    t[static_cast<size_t>(h - 1 - i)] = static_cast<q16_16_t>(-z_q16);
  }
  // Variance of the sampling distribution: mean over the unit interval of
  // the interpolated value squared; each interior segment contributes
  // (a^2 + ab + b^2) / 3, the two half segments at the ends a^2 / 2.
  int64_t acc = 0;  // Q32, times 3 * size
  for (int i = 0; i + 1 < kNormalTableSize; i++) {
    const int64_t a = t[static_cast<size_t>(i)], b = t[static_cast<size_t>(i) + 1];
    acc += a * a + a * b + b * b;
  }
  const int64_t end = t[0];
  acc += 3 * end * end;  // two half segments of a^2 each: 2 * 3 * a^2 / 2
  const uint64_t var_q32 = static_cast<uint64_t>(acc / (3 * kNormalTableSize));
  const uint64_t sd_q16 = khep_isqrt64(var_q32);  // sqrt(var) in Q16
  for (auto& v : t)
    v = static_cast<q16_16_t>((static_cast<int64_t>(v) * 65536) / static_cast<int64_t>(sd_q16));
  return t;
}

}  // namespace

const q16_16_t* NormalTable() {
  static const std::vector<q16_16_t> table = BuildNormalTable();
  return table.data();
}

}  // namespace khep::localisation
