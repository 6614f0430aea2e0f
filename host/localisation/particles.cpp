#include "khep/localisation/particles.hpp"

#include <vector>

namespace khep::localisation {

namespace {
// 2 pi 10^6 / 2^32 in Q32 (which is 2 pi 10^6 itself, rounded).
constexpr int64_t kUradPerA32Q32 = 6283185LL;

int64_t MulQ(int64_t a, int64_t q, int shift) {
  // a * q / 2^shift rounded, halves away from zero, for |a * q| < 2^63.
  const int64_t h = int64_t{1} << (shift - 1);
  return a >= 0 ? (a * q + h) >> shift : -((-a * q + h) >> shift);
}
}  // namespace

int32_t Angle32FromUrad(int64_t urad) {
  // Valid for |urad| < 2^63 / kAngle32PerUradQ24 (about 800 rad); the result
  // wraps modulo one turn.
  return static_cast<int32_t>(static_cast<uint32_t>(MulQ(urad, kAngle32PerUradQ24, 24)));
}

int64_t UradFromAngle32(int32_t a) { return MulQ(a, kUradPerA32Q32, 32); }

uint32_t Angle32FromMdeg(int64_t mdeg) {
  int64_t r = mdeg % 360000;
  if (r < 0) r += 360000;
  return static_cast<uint32_t>((r * 4294967296LL + 180000) / 360000);
}

namespace {
std::vector<int32_t> BuildSinTable() {
  std::vector<int32_t> t(4097);
  for (uint32_t i = 0; i <= 4096; i++) t[i] = angle32_sin(static_cast<uint32_t>(i << 20));
  return t;
}
}  // namespace

FastSinCos::FastSinCos() {
  static const std::vector<int32_t> table = BuildSinTable();
  t_ = table.data();
}

}  // namespace khep::localisation
