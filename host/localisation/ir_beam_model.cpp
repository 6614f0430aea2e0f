#include "khep/localisation/ir_beam_model.hpp"

#include <algorithm>
#include <stdexcept>

#include "khep/localisation/fx_math.hpp"

namespace khep::localisation {

namespace {
struct PoseMmDeg {
  int32_t x_mm, y_mm, deg;
};
std::vector<IrSensorPose> FromTable(const PoseMmDeg (&t)[kIrCount]) {
  std::vector<IrSensorPose> v;
  for (const auto& s : t)
    v.push_back(
        {s.x_mm * 1000, s.y_mm * 1000, Angle32FromMdeg(static_cast<int64_t>(s.deg) * 1000)});
  return v;
}
}  // namespace

std::vector<IrSensorPose> KheperaIrSensorPoses() {
  static const PoseMmDeg webots[kIrCount] = {{15, 27, 63},   {22, 21, 34},   {29, 7, 0},
                                             {29, -7, 0},    {22, -21, -36}, {15, -27, -68},
                                             {-29, -7, 180}, {-29, 7, 180}};
  return FromTable(webots);
}

std::vector<IrSensorPose> PlayerIrSensorPoses() {
  static const PoseMmDeg player[kIrCount] = {{10, 24, 90},    {19, 17, 45},   {25, 6, 0},
                                             {25, -6, 0},     {19, -17, -45}, {10, -24, -90},
                                             {-24, -10, 180}, {-24, 10, 180}};
  return FromTable(player);
}

IrBeamModel::IrBeamModel(const BeamMap* map, const mapping::IrResponse& curve,
                         const IrBeamParams& params)
    : map_(map), curve_(curve), p_(params) {
  if (p_.sensors.empty() || p_.sensors.size() > kMaxSensors)
    throw std::invalid_argument("IrBeamModel: need 1..16 sensors");
  if (p_.z_hit_pm < 0 || p_.z_rand_pm < 0 || p_.z_miss_pm < 0 ||
      p_.z_hit_pm + p_.z_rand_pm + p_.z_miss_pm != 1000)
    throw std::invalid_argument("IrBeamModel: z_hit + z_rand + z_miss must be 1000 per mille");
  if (p_.z_false_pm < 0 || p_.z_false_pm >= 1000)
    throw std::invalid_argument("IrBeamModel: z_false must be in [0, 1000) per mille");
  if (p_.raw_noise_pm < 0 || p_.floor_noise_raw < 0 || p_.model_sigma_um < 0 ||
      p_.sigma_min_um <= 0)
    throw std::invalid_argument("IrBeamModel: noise terms must be >= 0 and sigma_min_um > 0");
  if (p_.bin_shift < 6 || p_.bin_shift > 14)
    throw std::invalid_argument("IrBeamModel: bin_shift must be 6..14");
  if (p_.max_range_um <= 0 || (map && p_.max_range_um > map->max_range_um()))
    throw std::invalid_argument("IrBeamModel: max_range_um must be within the BeamMap's range");
  if (p_.weight_pm <= 0 || p_.weight_pm > 1000)
    throw std::invalid_argument("IrBeamModel: weight_pm must be in (0, 1000]");
  weight_q16_ = (static_cast<int64_t>(p_.weight_pm) << 16) / 1000;
  const int32_t binw = int32_t{1} << p_.bin_shift;
  bins_ = (p_.max_range_um + binw - 1) / binw;
  if (bins_ > 1024) throw std::invalid_argument("IrBeamModel: more than 1024 bins");
  raw_at_max_ = curve_.RawAt(p_.max_range_um);
  fx::TrigTablesQ14(&cos_q14_, &sin_q14_);
  BuildTable();
}

int IrBeamModel::MeasuredBin(uint16_t raw) const {
  if (static_cast<int32_t>(raw) < raw_at_max_) return bins_;
  const int32_t d = curve_.DistanceAt(raw);
  return std::min(d >> p_.bin_shift, bins_ - 1);
}

int IrBeamModel::ExpectedBin(int32_t range_um) const {
  if (range_um >= p_.max_range_um) return bins_;
  return std::max(0, range_um) >> p_.bin_shift;
}

namespace {
// num / den in Q32, num <= den, den > 0.
uint64_t FracQ32(uint64_t num, uint64_t den) {
  int s = 0;
  while ((den >> s) >= (uint64_t{1} << 31)) s++;
  const uint64_t d = den >> s;
  return d == 0 ? 0 : ((num >> s) << 32) / d;
}
}  // namespace

void IrBeamModel::BuildTable() {
  const int32_t binw = int32_t{1} << p_.bin_shift;
  const int n = bins_ + 1;
  table_.assign(static_cast<size_t>(n) * static_cast<size_t>(n), 0);
  sigma_um_.assign(static_cast<size_t>(n), 0);
  const uint64_t one = uint64_t{1} << 32;
  const uint64_t rand_each =
      (static_cast<uint64_t>(p_.z_rand_pm) << 32) / (1000u * static_cast<uint32_t>(bins_));
  const int32_t near_um = curve_.points().front().distance_um;  // saturation: nearer reads as this
  constexpr int kSub = 4;  // density samples per bin (midpoint rule)

  for (int e = 0; e < bins_; e++) {
    const int32_t r = std::max(e * binw + binw / 2, near_um);
    const int64_t signal = std::max<int64_t>(0, curve_.RawAt(r) - curve_.points().back().raw);
    const int64_t slope = std::max<int64_t>(1, curve_.SlopeRawPerM(r));
    // Raw-value noise in milli-counts, then micrometres through the slope.
    const int64_t rel_mc = p_.raw_noise_pm * signal;
    const int64_t floor_mc = static_cast<int64_t>(p_.floor_noise_raw) * 1000;
    const int64_t raw_sd_mc = static_cast<int64_t>(
        khep_isqrt64(static_cast<uint64_t>(rel_mc * rel_mc + floor_mc * floor_mc)));
    const int64_t noise = raw_sd_mc * 1000 / slope;  // um
    const int64_t model = p_.model_sigma_um;
    int64_t sigma =
        static_cast<int64_t>(khep_isqrt64(static_cast<uint64_t>(noise * noise + model * model)));
    sigma = std::max<int64_t>(sigma, p_.sigma_min_um);
    sigma_um_[static_cast<size_t>(e)] = static_cast<int32_t>(sigma);

    // Binned Gaussian mass: below 0 folds into bin 0, beyond the last bin
    // is read as "nothing".
    std::vector<uint64_t> mass(static_cast<size_t>(bins_), 0);
    uint64_t beyond = 0, total = 0;
    const int64_t sub = binw / kSub;
    const int64_t lo = (r - 6 * sigma) / sub - 1, hi = (r + 6 * sigma) / sub + 1;
    for (int64_t s = lo; s <= hi; s++) {
      const int64_t c = s * sub + sub / 2;
      const int64_t d = c - r;
      const int64_t q = (d * d << 16) / (2 * sigma * sigma);  // d^2 / (2 sigma^2), Q16
      const int64_t ex = -((q * fx::kLog2E) >> 16);
      const uint64_t g = ex < -(32 << 16) ? 0 : fx::Exp2Neg(static_cast<q16_16_t>(ex));
      total += g;
      const int64_t b = c < 0 ? 0 : c / binw;
      if (b >= bins_)
        beyond += g;
      else
        mass[static_cast<size_t>(b)] += g;
    }
    for (int m = 0; m < bins_; m++) {
      const uint64_t p = static_cast<uint64_t>(p_.z_hit_pm) *
                             FracQ32(mass[static_cast<size_t>(m)], total) / 1000u +
                         rand_each;
      table_[static_cast<size_t>(m) * n + e] = fx::Log2Prob32(p);
    }
    const uint64_t p_nothing = static_cast<uint64_t>(p_.z_hit_pm) * FracQ32(beyond, total) / 1000u +
                               (static_cast<uint64_t>(p_.z_miss_pm) << 32) / 1000u;
    table_[static_cast<size_t>(bins_) * n + e] = fx::Log2Prob32(std::min(p_nothing, one));
  }
  // Nothing expected within range.
  const uint64_t false_each =
      (static_cast<uint64_t>(p_.z_false_pm) << 32) / (1000u * static_cast<uint32_t>(bins_));
  for (int m = 0; m < bins_; m++)
    table_[static_cast<size_t>(m) * n + bins_] = fx::Log2Prob32(false_each);
  table_[static_cast<size_t>(bins_) * n + bins_] =
      fx::Log2Prob32((static_cast<uint64_t>(1000 - p_.z_false_pm) << 32) / 1000u);

  row_max_.assign(static_cast<size_t>(n), 0);
  for (int m = 0; m < n; m++) {
    q16_16_t best = table_[static_cast<size_t>(m) * n];
    for (int e = 1; e < n; e++) best = std::max(best, table_[static_cast<size_t>(m) * n + e]);
    row_max_[static_cast<size_t>(m)] = best;
  }
  // Expected shortfall per bin e: sum_m p(m | e) (row_max(m) - log p(m | e))
  // / sum_m p(m | e); the weights p are the table's own probabilities.
  shortfall_.assign(static_cast<size_t>(n), 0);
  for (int e = 0; e < n; e++) {
    uint64_t sp = 0;
    uint64_t sd = 0;
    for (int m = 0; m < n; m++) {
      const q16_16_t lp = table_[static_cast<size_t>(m) * n + e];
      const uint64_t pq = fx::Exp2Neg(lp) >> 8;  // Q0.24, so sums stay in 64 bits
      sp += pq;
      sd += pq * static_cast<uint64_t>(row_max_[static_cast<size_t>(m)] - lp);
    }
    shortfall_[static_cast<size_t>(e)] = sp == 0 ? 0 : static_cast<q16_16_t>(sd / sp);
  }
}

q16_16_t IrBeamModel::TypicalShortfall(const Input& z) const {
  const int ns = std::min<int>(z.count, static_cast<int>(p_.sensors.size()));
  q16_16_t s = 0;
  for (int j = 0; j < ns; j++)
    if (z.raw[j] != kIgnore) s += shortfall_[static_cast<size_t>(MeasuredBin(z.raw[j]))];
  return static_cast<q16_16_t>((static_cast<int64_t>(s) * weight_q16_) >> 16);
}

IrBeamModel::Scan IrBeamModel::Prepare(const Input& z) const {
  Scan s;
  const int ns = std::min<int>(z.count, static_cast<int>(p_.sensors.size()));
  const size_t n = static_cast<size_t>(bins_ + 1);
  s.count = 0;
  for (int j = 0; j < ns; j++) {
    if (z.raw[j] == kIgnore) continue;
    const int m = MeasuredBin(z.raw[j]);
    const int k = s.count++;
    s.rows[k] = table_.data() + static_cast<size_t>(m) * n;
    s.best += row_max_[static_cast<size_t>(m)];  // scaled below
    const IrSensorPose& sp = p_.sensors[static_cast<size_t>(j)];
    s.ox[k] = sp.x_um;
    s.oy[k] = sp.y_um;
    s.heading[k] = sp.theta;
    s.offsets = s.offsets || sp.x_um != 0 || sp.y_um != 0;
  }
  s.best = static_cast<q16_16_t>((static_cast<int64_t>(s.best) * weight_q16_) >> 16);
  return s;
}

q16_16_t IrBeamModel::LogLikelihood(const Input& z, const ParticleSet& ps, q16_16_t* out) const {
  const Scan s = Prepare(z);
  // The per-particle body spelled out (not Evaluate()) with the offset test
  // hoisted: this loop is most of an update's time.
  const size_t count = ps.size();
  const int32_t* xs = ps.x_um.data();
  const int32_t* ys = ps.y_um.data();
  const uint32_t* th = ps.theta.data();
  const int shift = p_.bin_shift;
  const int32_t max_range = p_.max_range_um;
  const int bins = bins_;
  const int64_t weight = weight_q16_;
  const q16_16_t not_free = p_.not_free_log2;
  const BeamMap& map = *map_;
  if (s.offsets) {
    for (size_t i = 0; i < count; i++) {
      const int32_t x = xs[i], y = ys[i];
      const uint32_t t = th[i];
      const int64_t c = cos_q14_[t >> 20], sn = sin_q14_[t >> 20];
      q16_16_t ll = 0;
      for (int j = 0; j < s.count; j++) {
        const int32_t sx = x + static_cast<int32_t>((c * s.ox[j] - sn * s.oy[j]) >> 14);
        const int32_t sy = y + static_cast<int32_t>((sn * s.ox[j] + c * s.oy[j]) >> 14);
        const int32_t r = map.Range(sx, sy, t + s.heading[j]);
        ll += s.rows[j][r >= max_range ? bins : r >> shift];
      }
      out[i] = (map.IsFree(x, y) ? 0 : not_free) +
               static_cast<q16_16_t>((static_cast<int64_t>(ll) * weight) >> 16);
    }
  } else {
    for (size_t i = 0; i < count; i++) {
      const int32_t x = xs[i], y = ys[i];
      const uint32_t t = th[i];
      q16_16_t ll = 0;
      for (int j = 0; j < s.count; j++) {
        const int32_t r = map.Range(x, y, t + s.heading[j]);
        ll += s.rows[j][r >= max_range ? bins : r >> shift];
      }
      out[i] = (map.IsFree(x, y) ? 0 : not_free) +
               static_cast<q16_16_t>((static_cast<int64_t>(ll) * weight) >> 16);
    }
  }
  return s.best;
}

q16_16_t IrBeamModel::PoseLogLikelihood(const Input& z, const Pose& x) const {
  return Evaluate(Prepare(z), x.x_um, x.y_um, x.theta);
}

}  // namespace khep::localisation
