#include "khep/slam/rbpf_slam.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "khep/localisation/fx_math.hpp"

namespace khep::slam {

namespace loc = khep::localisation;

namespace {

// a * q / 2^30 for a Q2.30 q, rounded toward minus infinity (an arithmetic
// shift, the same on every target).
int32_t MulQ30(int64_t a, int32_t q) { return static_cast<int32_t>((a * q) >> 30); }

void Mix(uint64_t* h, uint32_t v) {
  for (int b = 0; b < 4; b++) *h = (*h ^ ((v >> (8 * b)) & 0xFFu)) * 1099511628211ull;
}

}  // namespace

RbpfSlam::RbpfSlam(const SlamParams& params, const mapping::IrResponse& curve)
    : p_(params),
      curve_(curve),
      beam_(nullptr, curve, params.beam),
      motion_(params.motion),
      rng_(params.seed) {
  if (p_.particles < 1 || p_.particles > 4096)
    throw std::invalid_argument("SLAM: particles must be 1..4096");
  if (p_.resolution_um < 1000 || p_.resolution_um > 100000)
    throw std::invalid_argument("SLAM: resolution_um must be 1000..100000 (1..100 mm)");
  if (p_.update_travel_um <= 0 || p_.update_turn_mdeg <= 0)
    throw std::invalid_argument("SLAM: update_travel_um and update_turn_mdeg must be > 0");
  if (p_.cone_rays < 1 || p_.cone_rays > 9 || p_.cone_rays % 2 == 0)
    throw std::invalid_argument("SLAM: cone_rays must be odd, 1..9");
  if (p_.cone_half_mdeg < 0 || p_.cone_half_mdeg > 45000)
    throw std::invalid_argument("SLAM: cone_half_mdeg must be 0..45000");
  if (p_.match_levels < 0 || p_.match_levels > 8 || p_.match_max_steps < 1 ||
      p_.match_step_um < 0 || p_.match_step_mdeg < 0)
    throw std::invalid_argument("SLAM: match levels 0..8, steps >= 1, step sizes >= 0");
  if (p_.resample_ess_pm < 0 || p_.resample_ess_pm > 1000)
    throw std::invalid_argument("SLAM: resample_ess_pm must be 0..1000");
  if (p_.wall_p_pm <= 500 || p_.wall_p_pm >= 1000)
    throw std::invalid_argument("SLAM: wall_p_pm must be in (500, 1000)");
  if (p_.footprint_um < 0) throw std::invalid_argument("SLAM: footprint_um must be >= 0");
  if (p_.scan_weight_pm <= 0 || p_.scan_weight_pm > 1000)
    throw std::invalid_argument("SLAM: scan_weight_pm must be in (0, 1000]");
  if (p_.beam.sensors.size() > static_cast<size_t>(loc::IrBeamModel::kMaxSensors))
    throw std::invalid_argument("SLAM: at most 16 sensors");
  wall_log_odds_ = mapping::LogOddsFromProbability(p_.wall_p_pm / 1000.0);
  raw_at_max_range_ = curve_.RawAt(p_.inverse.max_range_um);
  for (int k = 0; k < p_.cone_rays; k++) {
    const int64_t off = p_.cone_rays == 1 ? 0
                                          : -static_cast<int64_t>(p_.cone_half_mdeg) +
                                                2 * k * p_.cone_half_mdeg / (p_.cone_rays - 1);
    ray_offsets_.push_back(loc::Angle32FromMdeg(off));
  }
  // The axis first: a nearer wall on another ray is still looked for, but
  // the axis's hit bounds every later ray's march.
  std::rotate(ray_offsets_.begin(), ray_offsets_.begin() + p_.cone_rays / 2,
              ray_offsets_.begin() + p_.cone_rays / 2 + 1);
  match_step_a32_ = loc::Angle32FromMdeg(p_.match_step_mdeg);
  weight_q16_ = (static_cast<int64_t>(p_.scan_weight_pm) << 16) / 1000;
  auto log2_pm = [](int32_t pm) {
    return loc::fx::Log2(static_cast<uint64_t>(std::max(pm, 1))) - loc::fx::Log2(1000);
  };
  log2_hit_ = log2_pm(p_.beam.z_hit_pm);
  log2_rand_ = log2_pm(p_.beam.z_rand_pm);
  log2_miss_ = log2_pm(p_.beam.z_miss_pm);
  update_turn_a32_ = loc::Angle32FromMdeg(p_.update_turn_mdeg);
  Start({0, 0, 0});
  started_ = false;
}

void RbpfSlam::Start(const loc::Pose& pose) {
  const size_t n = p_.particles;
  ps_.resize(n);
  maps_.clear();
  maps_.reserve(n);
  drift_urad_per_m_.assign(n, 0);
  turn_scale_ppm_.assign(n, 0);
  for (size_t i = 0; i < n; i++) {
    ps_.set_pose(i, pose);
    ps_.log_w[i] = 0;
    maps_.emplace_back(p_.resolution_um, 0, 0, p_.log_odds);
    if (i == 0) continue;  // one particle believes the odometry
    drift_urad_per_m_[i] =
        static_cast<int32_t>((static_cast<int64_t>(rng_.Normal()) * p_.drift_sd_urad_per_m) >> 16);
    turn_scale_ppm_[i] =
        static_cast<int32_t>((static_cast<int64_t>(rng_.Normal()) * p_.turn_scale_sd_ppm) >> 16);
  }
  started_ = true;
  have_odom_ = false;
  est_ = SlamEstimate();
  est_.best = est_.mean = pose;
  est_.ess = static_cast<uint32_t>(n);
}

void RbpfSlam::PrepareScan(const uint16_t* ir_ref, int count, uint8_t ignored_mask) {
  scan_.clear();
  const int n = std::min<int>(count, static_cast<int>(p_.beam.sensors.size()));
  for (int k = 0; k < n; k++) {
    if (k < 8 && ((ignored_mask >> k) & 1u)) continue;
    if (ir_ref[k] == loc::IrBeamModel::kIgnore) continue;
    const loc::IrSensorPose& s = p_.beam.sensors[static_cast<size_t>(k)];
    Beam b{s.x_um, s.y_um, s.theta, beam_.MeasuredBin(ir_ref[k]), ir_ref[k], -1, 0};
    if (ir_ref[k] >= raw_at_max_range_) {
      b.distance_um = curve_.DistanceAt(ir_ref[k]);
      const int64_t sigma = std::max<int64_t>(p_.endpoint_sigma_min_um,
                                              beam_.SigmaUm(beam_.ExpectedBin(b.distance_um)));
      b.two_sigma2 = 2 * sigma * sigma;
    }
    scan_.push_back(b);
  }
}

int32_t RbpfSlam::ExpectedRange(size_t i, int32_t x_um, int32_t y_um, uint32_t heading) const {
  mapping::OccupancyGrid::Reader r(maps_[i]);
  return Cast(&r, x_um, y_um, heading).wall_um;
}

RbpfSlam::Seen RbpfSlam::Cast(mapping::OccupancyGrid::Reader* reader, int32_t x_um, int32_t y_um,
                              uint32_t heading) const {
  const mapping::OccupancyGrid& g = reader->grid();
  const int64_t res = g.resolution_um();
  const int32_t step = std::max<int32_t>(1, g.resolution_um() / 2);
  const int32_t max_r = beam_.params().max_range_um;
  // March in cell units, Q16, so a step costs additions, not divisions.
  auto floor_div = [](int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); };
  const int64_t x0 = floor_div((static_cast<int64_t>(x_um) - g.origin_x_um()) * 65536, res);
  const int64_t y0 = floor_div((static_cast<int64_t>(y_um) - g.origin_y_um()) * 65536, res);
  int32_t wall = max_r, unknown = max_r;
  for (uint32_t off : ray_offsets_) {
    const uint32_t h = heading + off;
    const int32_t c = trig_.Cos(h), s = trig_.Sin(h);
    const int64_t ix = floor_div((static_cast<int64_t>(step) * c) >> 14, res);
    const int64_t iy = floor_div((static_cast<int64_t>(step) * s) >> 14, res);
    int64_t px = x0, py = y0;
    mapping::CellIndex last{INT32_MIN, INT32_MIN};
    const int32_t stop = std::min(wall, unknown);
    for (int32_t r = step; r < stop; r += step) {
      px += ix;
      py += iy;
      const mapping::CellIndex cell{static_cast<int32_t>(px >> 16), static_cast<int32_t>(py >> 16)};
      if (cell == last) continue;
      last = cell;
      const int16_t v = reader->Get(cell);
      if (v == mapping::kLogOddsUnknown) {
        unknown = r;
        break;
      }
      if (v > wall_log_odds_) {
        // The range is to the cell's centre along the ray, not to where the
        // ray entered it: the inverse model marks the cells whose centres
        // lie within half a band of the reading, so the entry point would
        // read every wall up to a cell nearer, and a scan match would push
        // the robot off each wall it follows by that much per update.
        int32_t cx, cy;
        g.CellCentreUm(cell, &cx, &cy);
        const int64_t along =
            (static_cast<int64_t>(cx - x_um) * c + static_cast<int64_t>(cy - y_um) * s) >> 30;
        wall = static_cast<int32_t>(std::clamp<int64_t>(along, 0, wall));
        break;
      }
    }
  }
  return {wall >= max_r ? kNoHit : wall, unknown >= max_r ? kNoHit : unknown};
}

q16_16_t RbpfSlam::BeamLog2(const Beam& b, const Seen& seen) const {
  if (seen.unknown_um != kNoHit && (seen.wall_um == kNoHit || seen.unknown_um < seen.wall_um)) {
    // Unknown before any wall: a reading nearer than the unknown cell
    // contradicts the free space in front of it; anything else is
    // uninformative.
    const bool near_hit =
        b.measured < beam_.bins() &&
        (b.measured << beam_.params().bin_shift) + p_.resolution_um < seen.unknown_um;
    if (near_hit) return beam_.LogProb(b.measured, beam_.bins());
    return beam_.RowMaxLog2(b.measured) - beam_.ShortfallLog2(b.measured);
  }
  return beam_.LogProb(b.measured, beam_.ExpectedBin(seen.wall_um));
}

q16_16_t RbpfSlam::EndpointLog2(mapping::OccupancyGrid::Reader* reader, const Beam& b, int32_t sx,
                                int32_t sy, uint32_t heading) const {
  const mapping::OccupancyGrid& g = reader->grid();
  const int32_t c = trig_.Cos(heading), s = trig_.Sin(heading);
  if (b.distance_um < 0) {
    // Nothing read: a wall the map holds on the axis within the reliable
    // range should have been seen.
    const int32_t step = std::max<int32_t>(1, g.resolution_um() / 2);
    for (int32_t r = step; r < p_.inverse.reliable_range_um; r += step) {
      const int16_t v = reader->Get(g.CellAt(sx + MulQ30(r, c), sy + MulQ30(r, s)));
      if (v != mapping::kLogOddsUnknown && v > wall_log_odds_) return log2_miss_;
    }
    return 0;
  }
  const int32_t ex = sx + MulQ30(b.distance_um, c), ey = sy + MulQ30(b.distance_um, s);
  const mapping::CellIndex e = g.CellAt(ex, ey);
  const int32_t w = p_.endpoint_window_um / g.resolution_um();
  int64_t best_d2 = -1;
  bool known = false;
  for (int32_t dy = -w; dy <= w; dy++) {
    for (int32_t dx = -w; dx <= w; dx++) {
      const mapping::CellIndex cell{e.x + dx, e.y + dy};
      const int16_t v = reader->Get(cell);
      if (v == mapping::kLogOddsUnknown) continue;
      known = true;
      if (v <= wall_log_odds_) continue;
      int32_t cx, cy;
      g.CellCentreUm(cell, &cx, &cy);
      const int64_t ddx = cx - ex, ddy = cy - ey;
      const int64_t d2 = ddx * ddx + ddy * ddy;
      if (best_d2 < 0 || d2 < best_d2) best_d2 = d2;
    }
  }
  if (best_d2 < 0 && known) return log2_rand_;  // free where the reading saw a wall
  // Unknown all round: as a hit one sigma off, the same for every particle.
  const int64_t d2 = best_d2 < 0 ? b.two_sigma2 / 2 : best_d2;
  const int64_t fall = d2 * loc::fx::kLog2E / b.two_sigma2;  // Q16 bits
  return loc::fx::Log2Add(log2_hit_ - static_cast<q16_16_t>(std::min<int64_t>(fall, 1 << 26)),
                          log2_rand_);
}

q16_16_t RbpfSlam::ScanLog2(size_t i, const loc::Pose& x) const {
  mapping::OccupancyGrid::Reader reader(maps_[i]);
  const int32_t c = trig_.Cos(x.theta), s = trig_.Sin(x.theta);
  q16_16_t ll = 0;
  for (const Beam& b : scan_) {
    const int32_t sx = x.x_um + MulQ30(b.ox_um, c) - MulQ30(b.oy_um, s);
    const int32_t sy = x.y_um + MulQ30(b.ox_um, s) + MulQ30(b.oy_um, c);
    ll += p_.endpoint_model ? EndpointLog2(&reader, b, sx, sy, x.theta + b.heading)
                            : BeamLog2(b, Cast(&reader, sx, sy, x.theta + b.heading));
  }
  return ll;
}

bool RbpfSlam::ScanSeesMap(size_t i, const loc::Pose& x) const {
  if (p_.endpoint_model) {
    for (const Beam& b : scan_) {
      if (b.distance_um >= 0) return true;
    }
  }
  mapping::OccupancyGrid::Reader reader(maps_[i]);
  const int32_t c = trig_.Cos(x.theta), s = trig_.Sin(x.theta);
  for (const Beam& b : scan_) {
    const int32_t sx = x.x_um + MulQ30(b.ox_um, c) - MulQ30(b.oy_um, s);
    const int32_t sy = x.y_um + MulQ30(b.ox_um, s) + MulQ30(b.oy_um, c);
    if (Cast(&reader, sx, sy, x.theta + b.heading).wall_um != kNoHit) return true;
  }
  return false;
}

q16_16_t RbpfSlam::MatchPrior(const loc::Pose& from, const loc::Pose& to) const {
  // -(d^2 / 2 sd^2) nats as base-2 Q16.16, per axis.
  auto term = [](int64_t d, int64_t sd) {
    return sd > 0 ? -(d * d * loc::fx::kLog2E) / (2 * sd * sd) : 0;
  };
  const int64_t dx = static_cast<int64_t>(to.x_um) - from.x_um;
  const int64_t dy = static_cast<int64_t>(to.y_um) - from.y_um;
  const int64_t dt_mdeg =
      (static_cast<int64_t>(static_cast<int32_t>(to.theta - from.theta)) * 360000) >> 32;
  return static_cast<q16_16_t>(term(dx, p_.match_prior_sd_um) + term(dy, p_.match_prior_sd_um) +
                               term(dt_mdeg, p_.match_prior_sd_mdeg));
}

void RbpfSlam::Match(size_t i) {
  const loc::Pose sampled = ps_.pose(i);
  loc::Pose cur = sampled;
  auto objective = [&](const loc::Pose& x) {
    return static_cast<q16_16_t>((static_cast<int64_t>(ScanLog2(i, x)) * weight_q16_) >> 16) +
           MatchPrior(sampled, x);
  };
  q16_16_t best = objective(cur);
  for (int level = 0; level < p_.match_levels; level++) {
    const int32_t dxy = p_.match_step_um >> level;
    const uint32_t dth = match_step_a32_ >> level;
    if (dxy == 0 && dth == 0) break;
    for (int n = 0; n < p_.match_max_steps; n++) {
      const loc::Pose cand[6] = {
          {cur.x_um + dxy, cur.y_um, cur.theta}, {cur.x_um - dxy, cur.y_um, cur.theta},
          {cur.x_um, cur.y_um + dxy, cur.theta}, {cur.x_um, cur.y_um - dxy, cur.theta},
          {cur.x_um, cur.y_um, cur.theta + dth}, {cur.x_um, cur.y_um, cur.theta - dth}};
      int pick = -1;
      for (int k = 0; k < 6; k++) {
        const q16_16_t v = objective(cand[k]);
        if (v > best) {  // strictly better: a flat score moves nothing
          best = v;
          pick = k;
        }
      }
      if (pick < 0) break;
      cur = cand[pick];
    }
  }
  ps_.set_pose(i, cur);
}

void RbpfSlam::ClearFootprint(mapping::OccupancyGrid* g, const loc::Pose& x) const {
  const int32_t r = p_.footprint_um / g->resolution_um();
  const mapping::CellIndex c0 = g->CellAt(x.x_um, x.y_um);
  for (int32_t dy = -r; dy <= r; dy++) {
    for (int32_t dx = -r; dx <= r; dx++) {
      if (dx * dx + dy * dy > r * r) continue;
      g->ApplyMiss({c0.x + dx, c0.y + dy});
    }
  }
}

void RbpfSlam::Integrate(mapping::OccupancyGrid* g, const loc::Pose& x) const {
  ClearFootprint(g, x);
  const int32_t c = trig_.Cos(x.theta), s = trig_.Sin(x.theta);
  for (const Beam& b : scan_) {
    PoseFx sp;
    sp.x_um = x.x_um + MulQ30(b.ox_um, c) - MulQ30(b.oy_um, s);
    sp.y_um = x.y_um + MulQ30(b.ox_um, s) + MulQ30(b.oy_um, c);
    sp.theta = x.theta + b.heading;
    const int32_t d_um = b.raw >= raw_at_max_range_ ? curve_.DistanceAt(b.raw) : -1;
    mapping::IntegrateIrReading(g, sp, d_um, p_.inverse);
  }
}

void RbpfSlam::Move(const loc::Pose& odom) {
  // Each particle's own odometry errors turn the odometry's heading change
  // before the motion model samples its noise about it.
  const int64_t dx = static_cast<int64_t>(odom.x_um) - last_odom_.x_um;
  const int64_t dy = static_cast<int64_t>(odom.y_um) - last_odom_.y_um;
  const int64_t trans_um =
      static_cast<int64_t>(khep_isqrt64(static_cast<uint64_t>(dx * dx + dy * dy)));
  const int64_t turn = static_cast<int32_t>(odom.theta - last_odom_.theta);
  one_.resize(1);
  for (size_t i = 0; i < ps_.size(); i++) {
    const int64_t extra = turn * turn_scale_ppm_[i] / 1000000 +
                          loc::Angle32FromUrad(drift_urad_per_m_[i] * trans_um / 1000000);
    loc::Pose cur = odom;
    cur.theta = odom.theta + static_cast<uint32_t>(extra);
    one_.set_pose(0, ps_.pose(i));
    one_.log_w[0] = 0;
    motion_.Apply({last_odom_, cur}, &one_, &rng_);
    ps_.set_pose(i, one_.pose(0));
    if (p_.drift_walk_urad_per_m > 0)
      drift_urad_per_m_[i] += static_cast<int32_t>(
          (static_cast<int64_t>(rng_.Normal()) * p_.drift_walk_urad_per_m) >> 16);
    if (p_.turn_scale_walk_ppm > 0)
      turn_scale_ppm_[i] += static_cast<int32_t>(
          (static_cast<int64_t>(rng_.Normal()) * p_.turn_scale_walk_ppm) >> 16);
  }
}

void RbpfSlam::Normalise() {
  q16_16_t top = ps_.log_w[0];
  for (q16_16_t w : ps_.log_w) top = std::max(top, w);
  constexpr q16_16_t kFloor = -(60 << 16);  // 2^-60: gone, but still ordered
  for (q16_16_t& w : ps_.log_w) w = std::max(w - top, kFloor);
}

void RbpfSlam::ComputeEstimate() {
  const size_t n = ps_.size();
  size_t best = 0;
  for (size_t i = 1; i < n; i++) {
    if (ps_.log_w[i] > ps_.log_w[best]) best = i;
  }
  // Weights Q16 (<= 65535), then normalised to sum to about 2^16. The
  // per-particle terms live in a member: this runs at every update.
  terms_.resize(n);
  uint64_t sum = 0, sum2 = 0;
  for (size_t i = 0; i < n; i++) {
    const uint64_t w = localisation::fx::Exp2Neg(ps_.log_w[i]) >> 16;
    terms_[i].wn = static_cast<int64_t>(w);
    sum += w;
    sum2 += w * w;
  }
  est_.ess = sum2 ? static_cast<uint32_t>(sum * sum / sum2) : static_cast<uint32_t>(n);
  est_.best_index = static_cast<uint32_t>(best);
  const loc::Pose b = ps_.pose(best);
  est_.best = b;
  constexpr int64_t kClampUm = int64_t{1} << 22;  // 4 m: keeps the sums in 64 bits
  int64_t mx = 0, my = 0, mt = 0;
  for (size_t i = 0; i < n; i++) {
    Term& t = terms_[i];
    t.wn = sum ? static_cast<int64_t>((static_cast<uint64_t>(t.wn) << 16) / sum) : 0;
    t.dx = std::clamp<int64_t>(static_cast<int64_t>(ps_.x_um[i]) - b.x_um, -kClampUm, kClampUm);
    t.dy = std::clamp<int64_t>(static_cast<int64_t>(ps_.y_um[i]) - b.y_um, -kClampUm, kClampUm);
    t.dt = loc::UradFromAngle32(static_cast<int32_t>(ps_.theta[i] - b.theta));
    mx += t.wn * t.dx;
    my += t.wn * t.dy;
    mt += t.wn * t.dt;
  }
  mx >>= 16;
  my >>= 16;
  mt >>= 16;
  int64_t sxx = 0, syy = 0, sxy = 0, stt = 0;
  for (const Term& t : terms_) {
    const int64_t ex = t.dx - mx, ey = t.dy - my, et = t.dt - mt;
    sxx += t.wn * ex * ex;
    syy += t.wn * ey * ey;
    sxy += t.wn * ex * ey;
    stt += t.wn * et * et;
  }
  est_.mean = {static_cast<int32_t>(b.x_um + mx), static_cast<int32_t>(b.y_um + my),
               b.theta + static_cast<uint32_t>(loc::Angle32FromUrad(mt))};
  est_.cov_xx_um2 = sxx >> 16;
  est_.cov_yy_um2 = syy >> 16;
  est_.cov_xy_um2 = sxy >> 16;
  est_.var_theta_urad2 = stt >> 16;
  est_.spread_um = static_cast<int32_t>(
      khep_isqrt64(static_cast<uint64_t>(std::max<int64_t>(0, est_.cov_xx_um2 + est_.cov_yy_um2))));
}

void RbpfSlam::Resample() {
  // Low-variance resampler (Thrun et al., Probabilistic Robotics, Table
  // 4.4): one random offset, n equally spaced pointers into the cumulative
  // weights. The best particle (weight >= the mean, so >= one step) keeps
  // at least one copy; its first copy is the new best.
  const size_t n = ps_.size();
  cum_.resize(n);
  uint64_t total = 0;
  for (size_t i = 0; i < n; i++) {
    total += localisation::fx::Exp2Neg(ps_.log_w[i]);
    cum_[i] = total;
  }
  const uint64_t step = total / n;
  uint64_t u = step ? rng_.Below64(step) : 0;
  scratch_.x_um.clear();
  scratch_.y_um.clear();
  scratch_.theta.clear();
  scratch_.log_w.clear();
  scratch_maps_.clear();
  scratch_maps_.reserve(n);
  scratch_drift_.clear();
  scratch_scale_.clear();
  size_t i = 0;
  uint32_t new_best = UINT32_MAX;
  for (size_t k = 0; k < n; k++, u += step) {
    while (i + 1 < n && cum_[i] <= u) i++;
    if (i == est_.best_index && new_best == UINT32_MAX) new_best = static_cast<uint32_t>(k);
    scratch_.x_um.push_back(ps_.x_um[i]);
    scratch_.y_um.push_back(ps_.y_um[i]);
    scratch_.theta.push_back(ps_.theta[i]);
    scratch_.log_w.push_back(0);
    scratch_maps_.push_back(maps_[i]);
    scratch_drift_.push_back(drift_urad_per_m_[i]);
    scratch_scale_.push_back(turn_scale_ppm_[i]);
  }
  std::swap(drift_urad_per_m_, scratch_drift_);
  std::swap(turn_scale_ppm_, scratch_scale_);
  std::swap(ps_, scratch_);
  std::swap(maps_, scratch_maps_);
  scratch_maps_.clear();  // drops the old grids' references to their tiles
  est_.best_index = new_best == UINT32_MAX ? 0 : new_best;
  resamples_++;
}

bool RbpfSlam::Update(const loc::Pose& odom, const uint16_t* ir_ref, int count,
                      uint8_t ignored_mask) {
  if (!started_) return false;
  if (!have_odom_) {
    // Every particle stands at the start: one map, shared by all.
    have_odom_ = true;
    last_odom_ = odom;
    PrepareScan(ir_ref, count, ignored_mask);
    Integrate(&maps_[0], ps_.pose(0));
    for (size_t i = 1; i < maps_.size(); i++) maps_[i] = maps_[0];
    updates_++;
    ComputeEstimate();
    return true;
  }
  const int64_t dx = static_cast<int64_t>(odom.x_um) - last_odom_.x_um;
  const int64_t dy = static_cast<int64_t>(odom.y_um) - last_odom_.y_um;
  const uint64_t travel = khep_isqrt64(static_cast<uint64_t>(dx * dx + dy * dy));
  const int32_t dt = static_cast<int32_t>(odom.theta - last_odom_.theta);
  const uint32_t turn = dt < 0 ? 0u - static_cast<uint32_t>(dt) : static_cast<uint32_t>(dt);
  if (travel < static_cast<uint64_t>(p_.update_travel_um) && turn < update_turn_a32_) return false;

  Move(odom);
  last_odom_ = odom;
  PrepareScan(ir_ref, count, ignored_mask);
  for (size_t i = 0; i < ps_.size(); i++) {
    if (p_.match_levels > 0 && ScanSeesMap(i, ps_.pose(i))) Match(i);
    const q16_16_t ll = ScanLog2(i, ps_.pose(i));
    ps_.log_w[i] += static_cast<q16_16_t>((static_cast<int64_t>(ll) * weight_q16_) >> 16);
  }
  Normalise();
  ComputeEstimate();
  for (size_t i = 0; i < ps_.size(); i++) Integrate(&maps_[i], ps_.pose(i));
  if (static_cast<uint64_t>(est_.ess) * 1000 <
      static_cast<uint64_t>(p_.resample_ess_pm) * ps_.size()) {
    Resample();
  }
  updates_++;
  return true;
}

size_t RbpfSlam::distinct_tile_bytes() const {
  std::vector<const void*> ids;
  for (const mapping::OccupancyGrid& g : maps_) g.AppendTileIds(&ids);
  std::sort(ids.begin(), ids.end());
  const size_t distinct = static_cast<size_t>(std::unique(ids.begin(), ids.end()) - ids.begin());
  return distinct * mapping::OccupancyGrid::kTileBytes;
}

uint64_t RbpfSlam::Hash() const {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < ps_.size(); i++) {
    Mix(&h, static_cast<uint32_t>(ps_.x_um[i]));
    Mix(&h, static_cast<uint32_t>(ps_.y_um[i]));
    Mix(&h, ps_.theta[i]);
    Mix(&h, static_cast<uint32_t>(ps_.log_w[i]));
    Mix(&h, static_cast<uint32_t>(drift_urad_per_m_[i]));
    Mix(&h, static_cast<uint32_t>(turn_scale_ppm_[i]));
    const uint64_t m = maps_[i].ContentHash();
    Mix(&h, static_cast<uint32_t>(m));
    Mix(&h, static_cast<uint32_t>(m >> 32));
  }
  for (int k = 0; k < 4; k++) Mix(&h, rng_.state()[k]);
  Mix(&h, est_.best_index);
  return h;
}

}  // namespace khep::slam
