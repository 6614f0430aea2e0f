#include "khep/localisation/hypotheses.hpp"

#include <khep/fixed.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "khep/localisation/fx_math.hpp"

namespace khep::localisation {
namespace {

// Weights as Q12 of the heaviest particle's: lighter than 2^-12 of it adds
// nothing, and the sums of w * dx^2 over 2^14 particles within a mode's
// reach (< 2^18 um) stay below 2^64.
constexpr int kWeightShift = 20;

int64_t Sq(int64_t v) { return v * v; }

int32_t SignedTurn(uint32_t a, uint32_t b) { return static_cast<int32_t>(a - b); }

uint32_t AbsTurn(uint32_t a, uint32_t b) {
  const int32_t d = SignedTurn(a, b);
  return d < 0 ? static_cast<uint32_t>(-static_cast<int64_t>(d)) : static_cast<uint32_t>(d);
}

int32_t MradFromAngle32(int32_t a) {
  const int64_t urad = UradFromAngle32(a);
  return static_cast<int32_t>(urad >= 0 ? (urad + 500) / 1000 : -((-urad + 500) / 1000));
}

}  // namespace

ModeFinder::ModeFinder(const HypothesesParams& params) : p_(params) {
  if (p_.cell_um < 1000) throw std::invalid_argument("hypotheses: cell_um under 1000");
  if (p_.heading_bits < 1 || p_.heading_bits > 8) {
    throw std::invalid_argument("hypotheses: heading_bits outside 1..8");
  }
  if (p_.merge_um < 0) throw std::invalid_argument("hypotheses: merge_um negative");
}

Hypotheses ModeFinder::Find(const ParticleSet& ps) {
  Hypotheses h;
  const size_t n = ps.size();
  h.particles = static_cast<uint32_t>(n);
  if (n == 0) return h;
  q16_16_t best = ps.log_w[0];
  int32_t min_x = ps.x_um[0], min_y = ps.y_um[0];
  for (size_t i = 1; i < n; i++) {
    best = std::max(best, ps.log_w[i]);
    min_x = std::min(min_x, ps.x_um[i]);
    min_y = std::min(min_y, ps.y_um[i]);
  }
  // 1. Bins: (x cell, y cell, heading) as one key, sorted with the index.
  const int hshift = 32 - p_.heading_bits;
  keyed_.resize(n);
  w_.resize(n);
  for (size_t i = 0; i < n; i++) {
    const uint64_t ix =
        static_cast<uint64_t>((static_cast<int64_t>(ps.x_um[i]) - min_x) / p_.cell_um);
    const uint64_t iy =
        static_cast<uint64_t>((static_cast<int64_t>(ps.y_um[i]) - min_y) / p_.cell_um);
    // Heading bins centred on multiples of their width, so 0 is a centre.
    const uint64_t ih = (ps.theta[i] + (1u << (hshift - 1))) >> hshift;
    keyed_[i] = {(ix << 40) | (iy << 16) | ih, static_cast<uint32_t>(i)};
    w_[i] = fx::Exp2Neg(ps.log_w[i] - best) >> kWeightShift;
    if (ps.log_w[i] == best) w_[i] = 1u << (32 - kWeightShift);
  }
  std::sort(keyed_.begin(), keyed_.end());
  bins_.clear();
  bin_of_.resize(n);
  uint64_t total = 0;
  for (size_t k = 0; k < n; k++) {
    const uint64_t key = keyed_[k].first;
    if (bins_.empty() || bins_.back().key != key) {
      Bin b;
      b.key = key;
      b.w = 0;
      const int64_t ix = static_cast<int64_t>(key >> 40),
                    iy = static_cast<int64_t>((key >> 16) & 0xFFFFFF);
      b.cx_um = static_cast<int32_t>(min_x + ix * p_.cell_um + p_.cell_um / 2);
      b.cy_um = static_cast<int32_t>(min_y + iy * p_.cell_um + p_.cell_um / 2);
      b.ctheta = static_cast<uint32_t>((key & 0xFFFF) << hshift);
      b.mode = -1;
      bins_.push_back(b);
    }
    const uint32_t i = keyed_[k].second;
    bins_.back().w += w_[i];
    total += w_[i];
    bin_of_[i] = static_cast<uint32_t>(bins_.size() - 1);
  }
  // 2. Heaviest bins first; each joins the first mode whose seed is near.
  order_.resize(bins_.size());
  for (size_t b = 0; b < bins_.size(); b++) order_[b] = static_cast<uint32_t>(b);
  std::sort(order_.begin(), order_.end(), [this](uint32_t a, uint32_t b) {
    return bins_[a].w != bins_[b].w ? bins_[a].w > bins_[b].w : bins_[a].key < bins_[b].key;
  });
  std::vector<uint32_t>& seeds = seeds_;
  seeds.clear();
  const int64_t merge2 = Sq(p_.merge_um);
  for (const uint32_t b : order_) {
    Bin& bin = bins_[b];
    for (size_t m = 0; m < seeds.size(); m++) {
      const Bin& s = bins_[seeds[m]];
      if (Sq(static_cast<int64_t>(bin.cx_um) - s.cx_um) +
                  Sq(static_cast<int64_t>(bin.cy_um) - s.cy_um) <=
              merge2 &&
          AbsTurn(bin.ctheta, s.ctheta) <= p_.merge_heading) {
        bin.mode = static_cast<int>(m);
        break;
      }
    }
    if (bin.mode < 0) {
      bin.mode = static_cast<int>(seeds.size());
      seeds.push_back(b);
    }
  }
  // 3. Means (about each seed's centre), then spreads (about the means).
  const size_t nm = seeds.size();
  acc_.assign(nm, Acc{});
  for (size_t i = 0; i < n; i++) {
    const Bin& bin = bins_[bin_of_[i]];
    Acc& a = acc_[static_cast<size_t>(bin.mode)];
    const Bin& s = bins_[seeds[static_cast<size_t>(bin.mode)]];
    const int64_t w = w_[i];
    a.w += static_cast<uint64_t>(w);
    a.n++;
    a.sx += w * (static_cast<int64_t>(ps.x_um[i]) - s.cx_um);
    a.sy += w * (static_cast<int64_t>(ps.y_um[i]) - s.cy_um);
    a.st += w * SignedTurn(ps.theta[i], s.ctheta);
  }
  for (size_t m = 0; m < nm; m++) {
    Acc& a = acc_[m];
    const Bin& s = bins_[seeds[m]];
    if (a.w == 0) {  // only particles lighter than 2^-12 of the best
      a.mean = {s.cx_um, s.cy_um, s.ctheta};
      continue;
    }
    const int64_t w = static_cast<int64_t>(a.w);
    a.mean.x_um = static_cast<int32_t>(s.cx_um + a.sx / w);
    a.mean.y_um = static_cast<int32_t>(s.cy_um + a.sy / w);
    a.mean.theta = s.ctheta + static_cast<uint32_t>(static_cast<int32_t>(a.st / w));
  }
  for (size_t i = 0; i < n; i++) {
    Acc& a = acc_[static_cast<size_t>(bins_[bin_of_[i]].mode)];
    const uint64_t w = w_[i];
    a.vxy += w * (static_cast<uint64_t>(Sq(static_cast<int64_t>(ps.x_um[i]) - a.mean.x_um) +
                                        Sq(static_cast<int64_t>(ps.y_um[i]) - a.mean.y_um)) >>
                  4);
    a.vt += w * static_cast<uint64_t>(Sq(MradFromAngle32(SignedTurn(ps.theta[i], a.mean.theta))));
  }
  // Heaviest first; equal weights keep the seeds' order.
  order_.resize(nm);
  for (size_t m = 0; m < nm; m++) order_[m] = static_cast<uint32_t>(m);
  std::stable_sort(order_.begin(), order_.end(),
                   [this](uint32_t a, uint32_t b) { return acc_[a].w > acc_[b].w; });
  uint64_t reported = 0;
  for (const uint32_t m : order_) {
    const Acc& a = acc_[m];
    const uint32_t share = total ? static_cast<uint32_t>((a.w * 65536 + total / 2) / total) : 0;
    if (share < p_.min_share_q16 || h.count >= kMaxModes || a.w == 0) continue;
    Mode& out = h.modes[static_cast<size_t>(h.count++)];
    out.mean = a.mean;
    out.share_q16 = share;
    out.particles = a.n;
    out.sd_xy_um = static_cast<int32_t>(khep_isqrt64(a.vxy / a.w * 16));
    out.sd_theta_mrad = static_cast<int32_t>(khep_isqrt64(a.vt / a.w));
    reported += a.w;
  }
  h.rest_share_q16 =
      total ? static_cast<uint32_t>(((total - reported) * 65536 + total / 2) / total) : 0;
  return h;
}

Hypotheses FindModes(const ParticleSet& ps, const HypothesesParams& params) {
  ModeFinder f(params);
  return f.Find(ps);
}

DrivePrediction PredictDrive(const Pose& start, uint32_t turn, const BeamMap& map,
                             const std::vector<IrSensorPose>& sensors, const SplitMotionParams& p) {
  static const FastSinCos trig;
  DrivePrediction d;
  const uint32_t heading = start.theta + turn;
  const int64_t c = trig.Cos(heading), s = trig.Sin(heading);  // Q2.30
  const size_t ns = std::min(sensors.size(), static_cast<size_t>(IrBeamModel::kMaxSensors));
  int32_t ox[IrBeamModel::kMaxSensors], oy[IrBeamModel::kMaxSensors];
  for (size_t j = 0; j < ns; j++) {
    ox[j] = static_cast<int32_t>(fx::MulShiftRound(c, sensors[j].x_um, 30) -
                                 fx::MulShiftRound(s, sensors[j].y_um, 30));
    oy[j] = static_cast<int32_t>(fx::MulShiftRound(s, sensors[j].x_um, 30) +
                                 fx::MulShiftRound(c, sensors[j].y_um, 30));
  }
  const int32_t step = std::max<int32_t>(p.step_um, 1000);
  for (int32_t along = 0;; along += step) {
    const int32_t x = start.x_um + static_cast<int32_t>(fx::MulShiftRound(c, along, 30));
    const int32_t y = start.y_um + static_cast<int32_t>(fx::MulShiftRound(s, along, 30));
    if (along > 0 && !map.IsFree(x, y)) {  // the start is where the robot is
      d.safe = false;
      d.length_um = along;
      return d;
    }
    std::array<int32_t, IrBeamModel::kMaxSensors> r;
    r.fill(BeamMap::kNoHit);
    bool wall = false;
    for (size_t j = 0; j < ns; j++) {
      r[j] = map.Range(x + ox[j], y + oy[j], heading + sensors[j].theta);
      if (j < 6 && r[j] <= p.stop_um) wall = true;
    }
    d.ranges_um.push_back(r);
    d.length_um = along;
    if (wall) {
      d.reached_wall = true;
      return d;
    }
    if (along + step > p.max_drive_um) return d;
  }
}

namespace {

// One mode's drive seen from its mean and from poses a spread away from it:
// per step and sensor the nearest and farthest range, and the span of the
// drive lengths. The mean's drive gives the steps, the length and safety.
struct ModeDrive {
  std::vector<std::array<int32_t, IrBeamModel::kMaxSensors>> lo, hi;
  int32_t length_um = 0, length_lo_um = 0, length_hi_um = 0;
  bool reached_wall = false;
  bool safe = true;
};

void PredictMode(const Mode& m, uint32_t turn, const BeamMap& map,
                 const std::vector<IrSensorPose>& sensors, const SplitMotionParams& p,
                 ModeDrive* out) {
  static const FastSinCos trig;
  const DrivePrediction mean = PredictDrive(m.mean, turn, map, sensors, p);
  out->lo = mean.ranges_um;
  out->hi = mean.ranges_um;
  out->length_um = out->length_lo_um = out->length_hi_um = mean.length_um;
  out->reached_wall = mean.reached_wall;
  out->safe = mean.safe;
  // Along and across the drive by the spread per axis, and turned by the
  // heading spread (each at least the floors).
  const int64_t d = std::max<int64_t>(p.sample_min_um, m.sd_xy_um * 46341LL >> 16);
  const uint32_t dt =
      Angle32FromUrad(1000LL * std::max<int64_t>(p.sample_min_mrad, m.sd_theta_mrad));
  const uint32_t heading = m.mean.theta + turn;
  const int64_t c = trig.Cos(heading), sn = trig.Sin(heading);
  const int32_t ax = static_cast<int32_t>(fx::MulShiftRound(c, d, 30));
  const int32_t ay = static_cast<int32_t>(fx::MulShiftRound(sn, d, 30));
  const Pose samples[6] = {
      {m.mean.x_um + ax, m.mean.y_um + ay, m.mean.theta},
      {m.mean.x_um - ax, m.mean.y_um - ay, m.mean.theta},
      {m.mean.x_um - ay, m.mean.y_um + ax, m.mean.theta},
      {m.mean.x_um + ay, m.mean.y_um - ax, m.mean.theta},
      {m.mean.x_um, m.mean.y_um, m.mean.theta + dt},
      {m.mean.x_um, m.mean.y_um, m.mean.theta - dt},
  };
  for (const Pose& q : samples) {
    const DrivePrediction e = PredictDrive(q, turn, map, sensors, p);
    out->length_lo_um = std::min(out->length_lo_um, e.length_um);
    out->length_hi_um = std::max(out->length_hi_um, e.length_um);
    const size_t steps = std::min(e.ranges_um.size(), out->lo.size());
    for (size_t k = 0; k < steps; k++) {
      for (size_t j = 0; j < IrBeamModel::kMaxSensors; j++) {
        out->lo[k][j] = std::min(out->lo[k][j], e.ranges_um[k][j]);
        out->hi[k][j] = std::max(out->hi[k][j], e.ranges_um[k][j]);
      }
    }
  }
}

// Sensor-steps at which two modes' readings differ whatever pose within
// their spreads is right: all of one's ranges within sharp_um, all of the
// other's differ_um or more beyond them (or none), over the steps both
// drives make; plus arrival_split when the two drives' length spans lie
// arrive_um or more apart and one of them ends at a wall: there the robot
// finds the wall, or open floor, where the other mode expects the opposite.
int PairSplit(const ModeDrive& a, const ModeDrive& b, size_t ns, const SplitMotionParams& p) {
  const size_t steps = std::min(a.lo.size(), b.lo.size());
  int split = 0;
  for (size_t k = 0; k < steps && split < p.split_cap; k++) {
    for (size_t j = 0; j < ns; j++) {
      const int64_t alo = a.lo[k][j], ahi = a.hi[k][j], blo = b.lo[k][j], bhi = b.hi[k][j];
      if ((ahi < p.sharp_um && blo >= ahi + p.differ_um) ||
          (bhi < p.sharp_um && alo >= bhi + p.differ_um)) {
        split++;
      }
    }
  }
  const bool walls = a.reached_wall || b.reached_wall;
  const int64_t gap = std::max<int64_t>(static_cast<int64_t>(a.length_lo_um) - b.length_hi_um,
                                        static_cast<int64_t>(b.length_lo_um) - a.length_hi_um);
  if (walls && gap >= p.arrive_um) split += p.arrival_split;
  return std::min(split, p.split_cap);
}

}  // namespace

SplitMotion ChooseSplitMotion(const Hypotheses& h, const BeamMap& map,
                              const std::vector<IrSensorPose>& sensors,
                              const SplitMotionParams& p) {
  SplitMotion best;
  std::array<int, kMaxModes> use{};
  int nm = 0;
  uint64_t considered = 0;
  for (int i = 0; i < h.count; i++) {
    if (h.modes[static_cast<size_t>(i)].share_q16 >= p.min_share_q16) {
      use[static_cast<size_t>(nm++)] = i;
      considered += h.modes[static_cast<size_t>(i)].share_q16;
    }
  }
  best.modes = nm;
  if (nm < 2 || p.headings < 1) return best;
  const size_t ns = std::min(sensors.size(), static_cast<size_t>(IrBeamModel::kMaxSensors));
  std::array<ModeDrive, kMaxModes> drive;
  int64_t best_utility = -1;
  // Candidates by growing turn, left before right: ties keep the smaller.
  for (int step = 0; step <= p.headings / 2; step++) {
    for (int sign = 1; sign >= -1; sign -= 2) {
      if ((step == 0 || 2 * step == p.headings) && sign < 0) continue;
      const int k = ((sign * step) % p.headings + p.headings) % p.headings;
      const int32_t turn_mdeg = sign * static_cast<int32_t>(360000LL * step / p.headings);
      const uint32_t turn = Angle32FromMdeg(turn_mdeg);
      bool safe = true;
      uint64_t len_w = 0;
      for (int a = 0; a < nm; a++) {
        const Mode& m = h.modes[static_cast<size_t>(use[static_cast<size_t>(a)])];
        ModeDrive& md = drive[static_cast<size_t>(a)];
        PredictMode(m, turn, map, sensors, p, &md);
        const bool heavy = static_cast<uint64_t>(m.share_q16) * 65536 >=
                           static_cast<uint64_t>(p.heavy_share_q16) * considered;
        if (heavy && !md.safe) safe = false;
        len_w += static_cast<uint64_t>(m.share_q16) * static_cast<uint64_t>(md.length_um);
      }
      if (!safe) continue;
      best.safe_candidates++;
      uint64_t num = 0, den = 0;
      for (int a = 0; a < nm; a++) {
        for (int b = a + 1; b < nm; b++) {
          const uint64_t wa = h.modes[static_cast<size_t>(use[static_cast<size_t>(a)])].share_q16;
          const uint64_t wb = h.modes[static_cast<size_t>(use[static_cast<size_t>(b)])].share_q16;
          const int split =
              PairSplit(drive[static_cast<size_t>(a)], drive[static_cast<size_t>(b)], ns, p);
          num += wa * wb * static_cast<uint64_t>(split) * 256;
          den += wa * wb;
        }
      }
      const int32_t split_q8 = den ? static_cast<int32_t>(num / den) : 0;
      if (split_q8 < p.min_split * 256) continue;
      const int64_t length = static_cast<int64_t>(len_w / considered);
      const int64_t utility =
          static_cast<int64_t>(split_q8) * p.length_scale_um / (p.length_scale_um + length);
      if (utility > best_utility) {
        best_utility = utility;
        best.found = true;
        best.candidate = k;
        best.turn_mdeg = turn_mdeg;
        best.split_q8 = split_q8;
        best.length_um = static_cast<int32_t>(length);
      }
    }
  }
  best.unsplittable = !best.found;
  return best;
}

}  // namespace khep::localisation
