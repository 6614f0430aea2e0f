#include "khep/localisation/localisability.hpp"

#include <khep/fixed.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace khep::localisation {

namespace {

// 4000 pi, rounded: a range change dr in um over two table headings (2 *
// 2 pi / N rad) is dr * N / (4000 pi) mm per rad.
constexpr int64_t k4000Pi = 12566;

int64_t Clamp(int64_t v, int64_t m) { return std::max(-m, std::min(m, v)); }

// sqrt of a non-negative 64-bit value.
int64_t Sqrt(int64_t v) {
  return v <= 0 ? 0 : static_cast<int64_t>(khep_isqrt64(static_cast<uint64_t>(v)));
}

// 1 / sqrt(lambda) for lambda in Q16.16 per mm^2, as um; kUnconstrained for
// lambda <= 0 (and a standard deviation beyond 1 km).
int32_t SdUm(int64_t lambda_q16) {
  if (lambda_q16 <= 0) return Localisability::kUnconstrained;
  // sqrt(lambda_q16) = sqrt(lambda) * 2^8; sd_um = 1000 / sqrt(lambda).
  const int64_t root = Sqrt(lambda_q16 << 16);  // sqrt(lambda) * 2^16
  if (root == 0) return Localisability::kUnconstrained;
  const int64_t sd = ((int64_t{1000} << 16) + root / 2) / root;
  return sd > 1000000000 ? Localisability::kUnconstrained : static_cast<int32_t>(sd);
}

}  // namespace

Localisability::Localisability(const BeamMap& map, const IrBeamModel& model,
                               const LocalisabilityParams& params)
    : params_(params) {
  if (params.cell_um < map.resolution_um() || params.cell_um > 1000000)
    throw std::invalid_argument("Localisability: cell_um must be from the map's cell to 1 m");
  if (params.heading_bits < 2 || params.heading_bits > 6)
    throw std::invalid_argument("Localisability: heading_bits must be 2..6");
  if (params.max_gradient_q8 < 256)
    throw std::invalid_argument("Localisability: max_gradient_q8 must be >= 256 (1.0)");
  const int64_t extent_x = static_cast<int64_t>(map.width()) * map.resolution_um();
  const int64_t extent_y = static_cast<int64_t>(map.height()) * map.resolution_um();
  width_ = static_cast<int32_t>(extent_x / params.cell_um);
  height_ = static_cast<int32_t>(extent_y / params.cell_um);
  origin_x_um_ = map.origin_x_um();
  origin_y_um_ = map.origin_y_um();
  const int n_head = headings();
  info_.assign(
      static_cast<size_t>(width_) * static_cast<size_t>(height_) * static_cast<size_t>(n_head),
      Info{});
  free_.assign(static_cast<size_t>(width_) * static_cast<size_t>(height_), 0);

  const std::vector<IrSensorPose>& sensors = model.params().sensors;
  const int32_t usable_um = model.params().max_range_um;
  const int32_t h = map.resolution_um();  // finite-difference step, either side
  const int dirs = 1 << map.dir_bits();
  const uint32_t dtheta = 1u << (32 - map.dir_bits());  // one table heading
  const int64_t gmax = params.max_gradient_q8;
  // The range at a point, or -1 when the table reads no wall in range or the
  // point is inside one (a difference across such a point says nothing).
  auto range = [&](int64_t x, int64_t y, uint32_t a) -> int64_t {
    const int32_t r = map.Range(static_cast<int32_t>(x), static_cast<int32_t>(y), a);
    return r == BeamMap::kNoHit || r <= 0 ? -1 : r;
  };
  // d range / d u (Q8, dimensionless) from ranges at -h, 0, +h: central
  // when both sides are known, one-sided otherwise.
  auto slope_q8 = [&](int64_t rm, int64_t r0, int64_t rp, int64_t step) -> int64_t {
    if (rm >= 0 && rp >= 0) return Clamp((rp - rm) * 256 / (2 * step), gmax);
    if (rp >= 0) return Clamp((rp - r0) * 256 / step, gmax);
    if (rm >= 0) return Clamp((r0 - rm) * 256 / step, gmax);
    return 0;
  };
  auto sensor_at = [&](int64_t cx, int64_t cy, uint32_t t, const IrSensorPose& s, int64_t* sx,
                       int64_t* sy) {
    const int64_t c = angle32_cos(t), sn = angle32_sin(t);  // Q30
    *sx = cx + ((c * s.x_um - sn * s.y_um) >> 30);
    *sy = cy + ((sn * s.x_um + c * s.y_um) >> 30);
  };

  for (int32_t iy = 0; iy < height_; iy++) {
    for (int32_t ix = 0; ix < width_; ix++) {
      const int64_t cx =
          origin_x_um_ + static_cast<int64_t>(ix) * params.cell_um + params.cell_um / 2;
      const int64_t cy =
          origin_y_um_ + static_cast<int64_t>(iy) * params.cell_um + params.cell_um / 2;
      const size_t cell =
          static_cast<size_t>(iy) * static_cast<size_t>(width_) + static_cast<size_t>(ix);
      free_[cell] = map.IsFree(static_cast<int32_t>(cx), static_cast<int32_t>(cy));
      if (!free_[cell]) continue;
      for (int k = 0; k < n_head; k++) {
        Info& out = info_[cell * static_cast<size_t>(n_head) + static_cast<size_t>(k)];
        const uint32_t t = Heading(k);
        for (const IrSensorPose& s : sensors) {
          int64_t sx, sy;
          sensor_at(cx, cy, t, s, &sx, &sy);
          const uint32_t a = t + s.theta;
          const int64_t r = range(sx, sy, a);
          if (r < 0 || r >= usable_um) continue;
          out.beams++;
          const int64_t sigma = model.SigmaUm(model.ExpectedBin(static_cast<int32_t>(r)));
          const int64_t gx = slope_q8(range(sx - h, sy, a), r, range(sx + h, sy, a), h);
          const int64_t gy = slope_q8(range(sx, sy - h, a), r, range(sx, sy + h, a), h);
          // Heading: the robot turned by one table step either way (the
          // sensor moves with it), in mm per rad, Q8.
          int64_t tmx, tmy, tpx, tpy;
          sensor_at(cx, cy, t - dtheta, s, &tmx, &tmy);
          sensor_at(cx, cy, t + dtheta, s, &tpx, &tpy);
          const int64_t rm = range(tmx, tmy, a - dtheta), rp = range(tpx, tpy, a + dtheta);
          int64_t dr = 0;  // range change over two steps
          if (rm >= 0 && rp >= 0)
            dr = rp - rm;
          else if (rp >= 0)
            dr = 2 * (rp - r);
          else if (rm >= 0)
            dr = 2 * (r - rm);
          const int64_t gt_q8 = dr * dirs * 256 / k4000Pi;
          // g_a g_b (Q16) / sigma_mm^2 = g_a g_b * 10^6 / sigma_um^2.
          const int64_t s2 = sigma * sigma;
          out.ixx_q16 += gx * gx * 1000000 / s2;
          out.ixy_q16 += gx * gy * 1000000 / s2;
          out.iyy_q16 += gy * gy * 1000000 / s2;
          out.itt_q16 += gt_q8 * gt_q8 * 1000000 / s2;
        }
      }
    }
  }
}

bool Localisability::CellOf(int32_t x_um, int32_t y_um, int32_t* ix, int32_t* iy) const {
  const int64_t dx = static_cast<int64_t>(x_um) - origin_x_um_;
  const int64_t dy = static_cast<int64_t>(y_um) - origin_y_um_;
  if (dx < 0 || dy < 0) return false;
  const int64_t gx = dx / params_.cell_um, gy = dy / params_.cell_um;
  if (gx >= width_ || gy >= height_) return false;
  *ix = static_cast<int32_t>(gx);
  *iy = static_cast<int32_t>(gy);
  return true;
}

void Localisability::Summarise(const Info& info, Summary* out) {
  const int64_t a = info.ixx_q16, b = info.ixy_q16, d = info.iyy_q16;
  const int64_t half_diff = (a - d) / 2;
  const int64_t disc = Sqrt(half_diff * half_diff + b * b);
  const int64_t mean = (a + d) / 2;
  const int64_t lmin = mean - disc, lmax = mean + disc;
  out->weak_sd_um = SdUm(lmin);
  out->strong_sd_um = SdUm(lmax);
  // Eigenvector of lmin: (b, lmin - a), or (lmin - d, b) when that one is
  // (nearly) zero; both are exact for a symmetric 2x2 matrix.
  int64_t vx = b, vy = lmin - a;
  if (std::llabs(vx) + std::llabs(vy) < std::llabs(lmin - d) + std::llabs(b)) {
    vx = lmin - d;
    vy = b;
  }
  if (vx < 0 || (vx == 0 && vy < 0)) {
    vx = -vx;
    vy = -vy;
  }
  const int64_t len = Sqrt(vx * vx + vy * vy);
  if (lmax <= 0 || len == 0) {
    out->weak_x_q14 = 1 << 14;
    out->weak_y_q14 = 0;
  } else {
    out->weak_x_q14 = static_cast<int32_t>(vx * (1 << 14) / len);
    out->weak_y_q14 = static_cast<int32_t>(vy * (1 << 14) / len);
  }
  // Heading: itt per rad^2, so 1 / sqrt(itt) rad = 10^6 / sqrt(itt) urad.
  if (info.itt_q16 <= 0) {
    out->heading_sd_urad = kUnconstrained;
  } else {
    const int64_t root = Sqrt(info.itt_q16 << 16);  // sqrt(itt) * 2^16
    out->heading_sd_urad = root == 0 ? kUnconstrained : (int64_t{1000000} << 16) / root;
  }
}

Localisability::Summary Localisability::AtHeading(int32_t ix, int32_t iy, int k) const {
  Summary s;
  s.free = Free(ix, iy);
  const Info& info = At(ix, iy, k);
  s.beams = info.beams;
  Summarise(info, &s);
  return s;
}

Localisability::Summary Localisability::AtCell(int32_t ix, int32_t iy) const {
  Summary s;
  s.free = Free(ix, iy);
  Info mean;
  int best = 0;
  const int n = headings();
  for (int k = 0; k < n; k++) {
    const Info& i = At(ix, iy, k);
    best = std::max<int>(best, i.beams);
    mean.ixx_q16 += i.ixx_q16;
    mean.ixy_q16 += i.ixy_q16;
    mean.iyy_q16 += i.iyy_q16;
    mean.itt_q16 += i.itt_q16;
  }
  mean.ixx_q16 /= n;
  mean.ixy_q16 /= n;
  mean.iyy_q16 /= n;
  mean.itt_q16 /= n;
  s.beams = best;
  Summarise(mean, &s);
  return s;
}

}  // namespace khep::localisation
