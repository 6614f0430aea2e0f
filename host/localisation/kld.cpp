#include "khep/localisation/kld.hpp"

namespace khep::localisation {

uint32_t KldSampleCount(uint32_t k, q16_16_t epsilon, q16_16_t z) {
  if (k <= 1 || epsilon <= 0) return 0;
  if (k > (1u << 20)) k = 1u << 20;
  const uint64_t km1 = k - 1;
  const uint64_t t_q32 = (uint64_t{2} << 32) / (9 * km1);  // 2 / (9 (k - 1)) < 1
  const uint64_t root_q32 = khep_isqrt64(t_q32 << 32);     // sqrt of it
  const int64_t c_q32 = static_cast<int64_t>(root_q32) * z >> 16;
  const int64_t x_q32 = (int64_t{1} << 32) - static_cast<int64_t>(t_q32) + c_q32;
  if (x_q32 <= 0) return 0;
  const uint64_t x_q16 = static_cast<uint64_t>(x_q32) >> 16;
  const uint64_t x3_q32 = (x_q16 * x_q16 * x_q16) >> 16;
  const uint64_t num = km1 * x3_q32;
  const uint64_t den = static_cast<uint64_t>(epsilon) << 17;  // 2 epsilon in Q32
  const uint64_t n = (num + den - 1) / den;
  return n > 0xFFFFFFFFu ? 0xFFFFFFFFu : static_cast<uint32_t>(n);
}

}  // namespace khep::localisation
