// Poses and the particle set, in the fixed-point units of the localiser.
//
// Units (every per-update path is integer):
//   position   int32 micrometres in the map frame (+-2147 m)
//   heading    angle32: uint32, 2^32 == one turn, counter-clockwise from +x,
//              so wrap-around is free
//   log-weight q16_16_t, base-2 logarithm (65536 == one bit), <= 0 after
//              normalisation (the best particle holds 0)
//   time       uint32 robot milliseconds (firmware timestamps)
#pragma once

#include <khep/fixed.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "khep/pose.hpp"

namespace khep::localisation {

// A particle's or the estimate's pose: khep's fixed-point pose (x_um, y_um,
// theta as angle32).
using Pose = khep::PoseFx;

// Structure of arrays: the sensor model streams x, y and theta of every
// particle, the resampler the weights; each array is contiguous.
struct ParticleSet {
  std::vector<int32_t> x_um;
  std::vector<int32_t> y_um;
  std::vector<uint32_t> theta;
  std::vector<q16_16_t> log_w;

  size_t size() const { return x_um.size(); }
  void resize(size_t n) {
    x_um.resize(n);
    y_um.resize(n);
    theta.resize(n);
    log_w.resize(n);
  }
  void reserve(size_t n) {
    x_um.reserve(n);
    y_um.reserve(n);
    theta.reserve(n);
    log_w.reserve(n);
  }
  Pose pose(size_t i) const { return {x_um[i], y_um[i], theta[i]}; }
  void set_pose(size_t i, const Pose& p) {
    x_um[i] = p.x_um;
    y_um[i] = p.y_um;
    theta[i] = p.theta;
  }
};

// Angle conversions (integer, rounded to nearest; 2^32 / (2 pi 10^6) =
// 683.565... angle32 units per microradian).
// That ratio in Q24 (11468322278 / 2^24 = 683.5652758...).
constexpr int64_t kAngle32PerUradQ24 = 11468322278LL;
// |urad| < 8e8 (about 800 rad); the result wraps modulo one turn, returned
// as the signed 32-bit pattern (add it to an angle32 to rotate).
int32_t Angle32FromUrad(int64_t urad);
// a taken as a signed angle in [-pi, pi), microradians.
int64_t UradFromAngle32(int32_t a);
// Milli-degrees, any value, to angle32 modulo one turn.
uint32_t Angle32FromMdeg(int64_t mdeg);

// sin and cos of an angle32 as Q2.30, equal to angle32_sin/cos (fixed.h)
// within 2 LSB: a 4096-step table of one turn filled from angle32_sin, whose
// own linear segments span 4 steps, so interpolating the table reproduces
// it. Inline and without fixed.c's portable wide multiplies: the motion
// model needs both for every particle.
class FastSinCos {
 public:
  FastSinCos();
  int32_t Sin(uint32_t a) const {
    const uint32_t i = a >> 20, f = a & 0xFFFFFu;
    const int64_t lo = t_[i], hi = t_[i + 1];
    return static_cast<int32_t>(lo + (((hi - lo) * f + (1 << 19)) >> 20));
  }
  int32_t Cos(uint32_t a) const { return Sin(a + 0x40000000u); }

 private:
  const int32_t* t_;  // 4097 entries
};

}  // namespace khep::localisation
