#include "khep/localisation/lamp_model.hpp"

#include <algorithm>
#include <stdexcept>

#include "khep/localisation/fx_math.hpp"

namespace khep::localisation {

namespace {
// Irradiance unit: g_pm / 1000 of a lamp's light at 1 m is g_pm; 1 m^2 in um^2.
constexpr int64_t kOneM2 = int64_t{1000000} * 1000000;
}  // namespace

std::vector<LampCurvePoint> RnrSdkLampTable() {
  return {{75000, 425}, {100000, 400}, {200000, 250}, {550000, 100}, {900000, 50}};
}

AmbientDarkLevels::AmbientDarkLevels(int32_t initial_raw, int32_t floor_raw)
    : floor_q8_(floor_raw * 256), initial_q8_(initial_raw * 256) {
  for (int32_t& v : q8_) v = -1;
}

void AmbientDarkLevels::Update(const uint16_t* raw, int n) {
  n = std::min(n, IrBeamModel::kMaxSensors);
  for (int k = 0; k < n; k++) {
    if (raw[k] == IrBeamModel::kIgnore) continue;
    const int32_t v = static_cast<int32_t>(raw[k]) * 256;
    int32_t& d = q8_[k];
    if (d < 0) {  // the first reading seeds the level (never below the floor)
      d = std::max(v, floor_q8_);
      continue;
    }
    // Noise of a few per cent either way moves the level; a reading far
    // below it is light, not darkness, and teaches nothing.
    if (v > d) {
      d += (v - d) / 32;
    } else if (v < d && d - v <= std::max(30 * 256, d / 10)) {
      d -= (d - v) / 128;
      d = std::max(d, floor_q8_);
    }
  }
}

int32_t AmbientDarkLevels::dark_raw(int k) const {
  const int32_t d = q8_[k] < 0 ? initial_q8_ : q8_[k];
  return (d + 128) >> 8;
}

LampModel::LampModel(const BeamMap* map, const LampModelParams& params) : map_(map), p_(params) {
  if (!map) throw std::invalid_argument("LampModel: no map");
  if (p_.sensors.empty() || p_.sensors.size() > static_cast<size_t>(kMaxSensors))
    throw std::invalid_argument("LampModel: need 1..16 sensors");
  if (p_.z_hit_pm <= 0 || p_.z_bright_pm < 0 || p_.z_rand_pm <= 0 ||
      p_.z_hit_pm + p_.z_bright_pm + p_.z_rand_pm != 1000)
    throw std::invalid_argument(
        "LampModel: z_hit + z_bright + z_rand must be 1000 per mille (z_hit, z_rand > 0)");
  if (p_.saturated_raw < 0 || p_.reference_dark_raw <= p_.saturated_raw ||
      p_.reference_dark_raw > 1023)
    throw std::invalid_argument("LampModel: need 0 <= saturated_raw < reference_dark_raw <= 1023");
  if (p_.back_pm < 0 || p_.back_pm > 1000 || p_.occluded_pm < 0 || p_.occluded_pm > 1000)
    throw std::invalid_argument("LampModel: back_pm and occluded_pm must be in [0, 1000]");
  if (p_.sigma_raw <= 0 || p_.relative_pm < 0 || p_.min_distance_um <= 0 || p_.vis_cell_um < 1000 ||
      p_.max_lamp_sd_um < 0)
    throw std::invalid_argument("LampModel: noise, distances and cells must be positive");
  if (p_.weight_pm <= 0 || p_.weight_pm > 1000)
    throw std::invalid_argument("LampModel: weight_pm must be in (0, 1000]");
  if (p_.curve.size() < 2) throw std::invalid_argument("LampModel: the curve needs 2 points");
  for (size_t i = 0; i < p_.curve.size(); i++) {
    const LampCurvePoint& c = p_.curve[i];
    if (c.distance_um <= 0 || c.light_raw < 0)
      throw std::invalid_argument("LampModel: curve distances must be > 0 and light >= 0");
    if (i > 0 &&
        (c.distance_um <= p_.curve[i - 1].distance_um || c.light_raw >= p_.curve[i - 1].light_raw))
      throw std::invalid_argument(
          "LampModel: the curve's distances must increase and its light fall");
  }
  weight_q16_ = (static_cast<int64_t>(p_.weight_pm) << 16) / 1000;
  max_light_ = p_.reference_dark_raw - p_.saturated_raw;
  for (auto it = p_.curve.rbegin(); it != p_.curve.rend(); ++it) {
    const int64_t d = it->distance_um;
    curve_log2e_.push_back(fx::Log2(static_cast<uint64_t>(1000 * kOneM2 / (d * d))));
    curve_light_.push_back(std::min(it->light_raw, max_light_));
  }
  fx::TrigTablesQ14(&cos_q14_, &sin_q14_);
  const int32_t extent_x = map_->width() * map_->resolution_um();
  const int32_t extent_y = map_->height() * map_->resolution_um();
  vis_w_ = (extent_x + p_.vis_cell_um - 1) / p_.vis_cell_um;
  vis_h_ = (extent_y + p_.vis_cell_um - 1) / p_.vis_cell_um;
  BuildTable();
}

void LampModel::BuildTable() {
  table_.assign(static_cast<size_t>(kLightBins) * kResidualSteps, 0);
  const q16_16_t log2_hit = fx::Log2(static_cast<uint64_t>(p_.z_hit_pm)) - fx::Log2(1000);
  const uint64_t rand_q32 = (static_cast<uint64_t>(p_.z_rand_pm) << 32) / (1000u * 1024u);
  for (int b = 0; b < kLightBins; b++) {
    const int64_t light = b * 16 + 8;
    const int64_t rel_mc = p_.relative_pm * light;  // milli-counts
    const int64_t floor_mc = int64_t{p_.sigma_raw} * 1000;
    const int64_t sigma_mc = static_cast<int64_t>(
        khep_isqrt64(static_cast<uint64_t>(rel_mc * rel_mc + floor_mc * floor_mc)));
    // log2 of the density's peak: z_hit / (sigma sqrt(2 pi)).
    const q16_16_t log2_peak =
        log2_hit - (fx::Log2(static_cast<uint64_t>(sigma_mc)) - fx::Log2(1000)) - fx::kLog2Sqrt2Pi;
    const int64_t width = std::max<int64_t>(1, max_light_ - light);  // saturated .. expected
    const uint64_t bright_q32 =
        (static_cast<uint64_t>(p_.z_bright_pm) << 32) / (1000u * static_cast<uint64_t>(width + 1));
    for (int s = 0; s < kResidualSteps; s++) {
      const int64_t r_mc = (static_cast<int64_t>(s - kResidualSteps / 2) * 2) * 1000;
      const int64_t q = ((r_mc * r_mc) << 16) / (2 * sigma_mc * sigma_mc);  // Q16
      const int64_t ex = log2_peak - ((q * fx::kLog2E) >> 16);
      uint64_t p = ex < -(32 << 16) ? 0 : fx::Exp2Neg(static_cast<q16_16_t>(ex));
      if (r_mc <= 0 && -r_mc <= width * 1000) p += bright_q32;
      p += rand_q32;
      table_[static_cast<size_t>(b) * kResidualSteps + static_cast<size_t>(s)] =
          fx::Log2Prob32(std::min<uint64_t>(p, 0xFFFFFFFFu));
    }
  }
}

int LampModel::SetLamps(const std::vector<LampLandmark>& lamps) {
  std::vector<LampLandmark> use;
  for (const LampLandmark& l : lamps) {
    if (l.sd_um < 0 || l.sd_um > p_.max_lamp_sd_um) continue;
    if (use.size() == static_cast<size_t>(kMaxLamps)) break;
    use.push_back(l);
  }
  const bool same =
      use.size() == lamps_.size() &&
      std::equal(use.begin(), use.end(), lamps_.begin(), [](const auto& a, const auto& b) {
        return a.x_um == b.x_um && a.y_um == b.y_um && a.sd_um == b.sd_um;
      });
  if (same) return lamp_count();
  // Positions unchanged (only the spread moved): the visibility stays.
  const bool same_places =
      use.size() == lamps_.size() &&
      std::equal(use.begin(), use.end(), lamps_.begin(),
                 [](const auto& a, const auto& b) { return a.x_um == b.x_um && a.y_um == b.y_um; });
  lamps_ = use;
  lamp_sd2_.clear();
  for (const LampLandmark& l : lamps_) lamp_sd2_.push_back(int64_t{l.sd_um} * l.sd_um);
  if (same_places) return lamp_count();
  vis_.assign(static_cast<size_t>(vis_w_) * static_cast<size_t>(vis_h_), 0);
  // A ray that meets a wall within this of the lamp still sees it: a lamp
  // standing by a wall, or a place's cell centre behind a thin one.
  const int64_t margin_um = 30000;
  for (int32_t iy = 0; iy < vis_h_; iy++) {
    for (int32_t ix = 0; ix < vis_w_; ix++) {
      const int32_t cx = map_->origin_x_um() + ix * p_.vis_cell_um + p_.vis_cell_um / 2;
      const int32_t cy = map_->origin_y_um() + iy * p_.vis_cell_um + p_.vis_cell_um / 2;
      uint8_t mask = 0;
      for (size_t l = 0; l < lamps_.size(); l++) {
        const int64_t dx = int64_t{lamps_[l].x_um} - cx, dy = int64_t{lamps_[l].y_um} - cy;
        const int64_t d =
            static_cast<int64_t>(khep_isqrt64(static_cast<uint64_t>(dx * dx + dy * dy)));
        bool seen = d <= margin_um;
        if (!seen) {
          const uint32_t h = static_cast<uint32_t>(
                                 angle16_atan2(static_cast<int32_t>(dy), static_cast<int32_t>(dx)))
                             << 16;
          const int32_t r = map_->CastExact(cx, cy, h, static_cast<int32_t>(d));
          seen = r == BeamMap::kNoHit || r >= d - margin_um;
        }
        if (seen) mask = static_cast<uint8_t>(mask | (1u << l));
      }
      vis_[static_cast<size_t>(iy) * static_cast<size_t>(vis_w_) + static_cast<size_t>(ix)] = mask;
    }
  }
  return lamp_count();
}

uint8_t LampModel::VisibleMask(int32_t x_um, int32_t y_um) const {
  const int64_t ix = (int64_t{x_um} - map_->origin_x_um()) / p_.vis_cell_um;
  const int64_t iy = (int64_t{y_um} - map_->origin_y_um()) / p_.vis_cell_um;
  if (x_um < map_->origin_x_um() || y_um < map_->origin_y_um() || ix >= vis_w_ || iy >= vis_h_)
    return 0xFF;  // off the map: nothing known of the walls
  return vis_[static_cast<size_t>(iy) * static_cast<size_t>(vis_w_) + static_cast<size_t>(ix)];
}

bool LampModel::Visible(int lamp, int32_t x_um, int32_t y_um) const {
  return lamp >= 0 && lamp < lamp_count() && ((VisibleMask(x_um, y_um) >> lamp) & 1u);
}

int64_t LampModel::Irradiance(int32_t x, int32_t y, int64_t c, int64_t s, uint8_t visible) const {
  const int64_t min_d2 = int64_t{p_.min_distance_um} * p_.min_distance_um;
  const int64_t front_pm = 1000 - p_.back_pm;
  int64_t e = 0;
  for (size_t l = 0; l < lamps_.size(); l++) {
    const int64_t dx = int64_t{lamps_[l].x_um} - x, dy = int64_t{lamps_[l].y_um} - y;
    const int64_t d2 = dx * dx + dy * dy;
    const int64_t dot = (dx * c + dy * s) >> 14;  // um along the sensor's axis
    int64_t g = p_.back_pm;
    if (dot > 0 && d2 > 0) g += front_pm * dot * dot / d2;  // cos^2 of the angle off axis
    if (!((visible >> l) & 1u)) g = g * p_.occluded_pm / 1000;
    e += g * kOneM2 / (std::max(d2, min_d2) + lamp_sd2_[l]);
  }
  return e;
}

int32_t LampModel::LightFromE(int64_t e) const {
  if (e <= 0) return 0;
  const q16_16_t x = fx::Log2(static_cast<uint64_t>(e));
  const size_t n = curve_log2e_.size();
  size_t i = 1;  // the segment (i - 1, i), the end segments carried on
  while (i + 1 < n && x > curve_log2e_[i]) i++;
  const int64_t x0 = curve_log2e_[i - 1], x1 = curve_log2e_[i];
  const int64_t l0 = curve_light_[i - 1], l1 = curve_light_[i];
  const int64_t l = l0 + (l1 - l0) * (x - x0) / (x1 - x0);
  return static_cast<int32_t>(std::clamp<int64_t>(l, 0, max_light_));
}

int32_t LampModel::ExpectedFromE(int64_t e, int32_t dark) const {
  dark = std::clamp(dark, p_.saturated_raw + 1, 1023);
  const int32_t light = LightFromE(e);
  return dark - static_cast<int32_t>(int64_t{light} * (dark - p_.saturated_raw) / max_light_);
}

int32_t LampModel::LightAtDistance(int32_t distance_um) const {
  const int64_t d = std::max(distance_um, 1);
  return LightFromE(1000 * kOneM2 / (d * d));
}

int32_t LampModel::ExpectedRaw(const Pose& x, int k, int32_t dark_raw) const {
  const uint32_t t = x.theta;
  const IrSensorPose& sp = p_.sensors[static_cast<size_t>(k)];
  const int64_t c = cos_q14_[t >> 20], s = sin_q14_[t >> 20];
  const int32_t sx = x.x_um + static_cast<int32_t>((c * sp.x_um - s * sp.y_um) >> 14);
  const int32_t sy = x.y_um + static_cast<int32_t>((s * sp.x_um + c * sp.y_um) >> 14);
  const uint32_t h = t + sp.theta;
  const int64_t e =
      Irradiance(sx, sy, cos_q14_[h >> 20], sin_q14_[h >> 20], VisibleMask(x.x_um, x.y_um));
  return ExpectedFromE(e, dark_raw);
}

q16_16_t LampModel::ScorePose(const Input& z, int32_t x, int32_t y, uint32_t t) const {
  const uint8_t visible = VisibleMask(x, y);
  const int64_t c = cos_q14_[t >> 20], s = sin_q14_[t >> 20];
  const int n = std::min<int>(z.count, static_cast<int>(p_.sensors.size()));
  const int32_t sat = p_.saturated_raw;
  q16_16_t ll = 0;
  for (int k = 0; k < n; k++) {
    if (z.raw[k] == kIgnore) continue;
    const IrSensorPose& sp = p_.sensors[static_cast<size_t>(k)];
    const int32_t sx = x + static_cast<int32_t>((c * sp.x_um - s * sp.y_um) >> 14);
    const int32_t sy = y + static_cast<int32_t>((s * sp.x_um + c * sp.y_um) >> 14);
    const uint32_t h = t + sp.theta;
    const int64_t e = Irradiance(sx, sy, cos_q14_[h >> 20], sin_q14_[h >> 20], visible);
    const int32_t dark = std::clamp(z.dark[k], sat + 1, 1023);
    const int32_t expected = std::max(ExpectedFromE(e, dark), sat);
    const int32_t measured = std::max<int32_t>(z.raw[k], sat);
    const int32_t light_bin = std::min((dark - expected) >> 4, kLightBins - 1);
    const int32_t step =
        std::clamp((measured - expected) / 2 + kResidualSteps / 2, 0, kResidualSteps - 1);
    ll += table_[static_cast<size_t>(light_bin) * kResidualSteps + static_cast<size_t>(step)];
  }
  return static_cast<q16_16_t>((static_cast<int64_t>(ll) * weight_q16_) >> 16);
}

q16_16_t LampModel::LogLikelihood(const Input& z, const ParticleSet& ps, q16_16_t* out) const {
  q16_16_t best = INT32_MIN;
  for (size_t i = 0; i < ps.size(); i++) {
    out[i] = ScorePose(z, ps.x_um[i], ps.y_um[i], ps.theta[i]);
    best = std::max(best, out[i]);
  }
  return ps.size() == 0 ? 0 : best;
}

q16_16_t LampModel::PoseLogLikelihood(const Input& z, const Pose& x) const {
  return ScorePose(z, x.x_um, x.y_um, x.theta);
}

}  // namespace khep::localisation
