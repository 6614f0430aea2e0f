#include "khep/localisation/odom_motion_model.hpp"

#include <algorithm>

namespace khep::localisation {

namespace {
constexpr q16_16_t kAlphaMax = 4 << 16;
constexpr int64_t kHalfTurnUrad = 3141593;

// Noise magnitude of a rotation: min(|rot|, pi - |rot|), microradians.
int64_t RotNoiseUrad(int32_t rot) {
  int64_t r = UradFromAngle32(rot);
  if (r < 0) r = -r;
  return std::min(r, kHalfTurnUrad - r);
}

// sqrt(alpha_a * a^2 + alpha_b * b^2) * 256, from Q16 alphas; a, b <= ~3.2e6.
int64_t SdQ8(q16_16_t alpha_a, int64_t a, q16_16_t alpha_b, int64_t b) {
  const uint64_t v = static_cast<uint64_t>(alpha_a) * static_cast<uint64_t>(a * a) +
                     static_cast<uint64_t>(alpha_b) * static_cast<uint64_t>(b * b);
  // sqrt(Q16 variance) = Q8; capped at 2^29 (a 2 rad deviation is already
  // uniform for a heading) so the later unit conversion cannot overflow.
  return std::min<int64_t>(static_cast<int64_t>(khep_isqrt64(v)), int64_t{1} << 29);
}
}  // namespace

OdomMotionModel::OdomMotionModel(const OdomMotionParams& p) : p_(p) {
  p_.alpha1 = std::clamp(p_.alpha1, 0, kAlphaMax);
  p_.alpha2 = std::clamp(p_.alpha2, 0, kAlphaMax);
  p_.alpha3 = std::clamp(p_.alpha3, 0, kAlphaMax);
  p_.alpha4 = std::clamp(p_.alpha4, 0, kAlphaMax);
}

void OdomMotionModel::SetAlpha1(q16_16_t alpha1) { p_.alpha1 = std::clamp(alpha1, 0, kAlphaMax); }

OdomMotionModel::Decomposition OdomMotionModel::Decompose(const Input& u) const {
  Decomposition d;
  const int64_t dx = static_cast<int64_t>(u.cur.x_um) - u.prev.x_um;
  const int64_t dy = static_cast<int64_t>(u.cur.y_um) - u.prev.y_um;
  const uint64_t d2 = static_cast<uint64_t>(dx * dx + dy * dy);
  uint64_t t = khep_isqrt64(d2);
  if (d2 - t * t > t) t++;  // round to nearest
  d.trans_um = static_cast<int32_t>(std::min<uint64_t>(t, kMaxTransUm));
  if (d.trans_um >= p_.min_trans_for_heading_um) {
    // atan2 needs int32 arguments: scale both down together if needed.
    int64_t ax = dx, ay = dy;
    while (ax > INT32_MAX || ax < -INT32_MAX || ay > INT32_MAX || ay < -INT32_MAX) {
      ax /= 2;
      ay /= 2;
    }
    const uint32_t travel =
        static_cast<uint32_t>(angle16_atan2(static_cast<int32_t>(ay), static_cast<int32_t>(ax)))
        << 16;
    d.rot1 = static_cast<int32_t>(travel - u.prev.theta);
  }
  d.rot2 = static_cast<int32_t>(u.cur.theta - u.prev.theta - static_cast<uint32_t>(d.rot1));

  const int64_t r1 = RotNoiseUrad(d.rot1), r2 = RotNoiseUrad(d.rot2);
  const int64_t tr = d.trans_um;
  const int64_t sd_rot1_urad_q8 = SdQ8(p_.alpha1, r1, p_.alpha2, tr);
  const int64_t sd_rot2_urad_q8 = SdQ8(p_.alpha1, r2, p_.alpha2, tr);
  // alpha4 (rot1^2 + rot2^2): both rotations under one alpha.
  const uint64_t vt = static_cast<uint64_t>(p_.alpha3) * static_cast<uint64_t>(tr * tr) +
                      static_cast<uint64_t>(p_.alpha4) * static_cast<uint64_t>(r1 * r1) +
                      static_cast<uint64_t>(p_.alpha4) * static_cast<uint64_t>(r2 * r2);
  d.sd_trans_um_q8 = static_cast<int64_t>(khep_isqrt64(vt));
  d.sd_rot1_a32_q8 = (sd_rot1_urad_q8 * kAngle32PerUradQ24 + (int64_t{1} << 23)) >> 24;
  d.sd_rot2_a32_q8 = (sd_rot2_urad_q8 * kAngle32PerUradQ24 + (int64_t{1} << 23)) >> 24;
  return d;
}

void OdomMotionModel::Apply(const Input& u, ParticleSet* ps, Rng* rng) const {
  const Decomposition d = Decompose(u);
  if (d.trans_um == 0 && d.rot1 == 0 && d.rot2 == 0) return;
  const size_t n = ps->size();
  int32_t* xs = ps->x_um.data();
  int32_t* ys = ps->y_um.data();
  uint32_t* th = ps->theta.data();
  for (size_t i = 0; i < n; i++) {
    // Noise = z * sd: Q16 * Q8 -> shift 24, rounded towards -inf (a
    // deterministic choice; the bias is below one unit).
    const int32_t n1 = static_cast<int32_t>((rng->Normal() * d.sd_rot1_a32_q8) >> 24);
    const int64_t nt = (rng->Normal() * d.sd_trans_um_q8) >> 24;
    const int32_t n2 = static_cast<int32_t>((rng->Normal() * d.sd_rot2_a32_q8) >> 24);
    // Binary angles wrap: subtract as unsigned (a signed difference near
    // +-180 deg overflows, which is undefined).
    const uint32_t heading = th[i] + (static_cast<uint32_t>(d.rot1) - static_cast<uint32_t>(n1));
    const int64_t trans = d.trans_um - nt;
    xs[i] += static_cast<int32_t>((trans * trig_.Cos(heading) + (1 << 29)) >> 30);
    ys[i] += static_cast<int32_t>((trans * trig_.Sin(heading) + (1 << 29)) >> 30);
    th[i] = heading + (static_cast<uint32_t>(d.rot2) - static_cast<uint32_t>(n2));
  }
}

}  // namespace khep::localisation
