#include "khep/localisation/particle_filter.hpp"

#include <algorithm>
#include <stdexcept>

#include "khep/localisation/fx_math.hpp"
#include "khep/localisation/kld.hpp"

namespace khep::localisation {

namespace {
// log2(a) for a Q16.16 fraction in (0, 1].
q16_16_t Log2OfQ16(q16_16_t a) { return fx::Log2(static_cast<uint64_t>(a) << 16) - (32 << 16); }

// Shift s so that |v| >> s < 2^bits for |v| <= max_abs.
int ShiftToFit(uint64_t max_abs, int bits) {
  int s = 0;
  while ((max_abs >> s) >= (uint64_t{1} << bits)) s++;
  return s;
}

int64_t DivRound(int64_t a, int64_t b) {  // b > 0
  return a >= 0 ? (a + b / 2) / b : -((-a + b / 2) / b);
}
}  // namespace

const char* SearchStageName(SearchStage s) {
  switch (s) {
    case SearchStage::kLocal:
      return "local";
    case SearchStage::kGlobal:
      return "global";
    case SearchStage::kTracking:
      break;
  }
  return "tracking";
}

ParticleFilter::ParticleFilter(const FilterParams& params) : p_(params), rng_(params.seed) {
  if (p_.n_min < 1 || p_.n_max < p_.n_min || p_.n_max > (1u << 18))
    throw std::invalid_argument("ParticleFilter: need 1 <= n_min <= n_max <= 2^18");
  if (p_.alpha_slow < 0 || p_.alpha_fast < 0 || p_.alpha_slow > 65536 || p_.alpha_fast > 65536)
    throw std::invalid_argument("ParticleFilter: alphas must be in [0, 1]");
  if (p_.injection_max < 0 || p_.injection_max > 65535 || p_.global_injection < 0 ||
      p_.global_injection > 65535)
    throw std::invalid_argument(
        "ParticleFilter: injection_max and global_injection must be in [0, 1)");
  if (p_.injected_log_w > 0 || p_.injected_log_w < p_.log_w_floor)
    throw std::invalid_argument("ParticleFilter: injected_log_w must be in [log_w_floor, 0]");
  if (p_.injection_margin_log2 < 0 || p_.injection_margin_log2 > (16 << 16))
    throw std::invalid_argument("ParticleFilter: injection_margin_log2 must be in [0, 16] bits");
  if (p_.local_search_travel_um < 0 || p_.local_verify_um < 0 || p_.local_forget_travel_um < 0 ||
      p_.local_search_turn_urad < 0 || p_.local_injection < 0 || p_.local_injection > 65535 ||
      p_.local_sd_xy_um < 0 || p_.local_sd_xy_growth_um_s < 0 ||
      p_.local_sd_xy_max_um < p_.local_sd_xy_um || p_.local_sd_theta_urad < 0 ||
      p_.local_sd_theta_growth_urad_s < 0 || p_.local_sd_theta_max_urad < p_.local_sd_theta_urad)
    throw std::invalid_argument(
        "ParticleFilter: local search needs travels, turn, spreads >= 0, max spreads >= start "
        "spreads and local_injection in [0, 1)");
  if (p_.tracking_injection_sd_xy_um < 0 || p_.tracking_injection_sd_theta_urad < 0)
    throw std::invalid_argument("ParticleFilter: tracking injection spreads must be >= 0");
  if (p_.global_temper <= 0 || p_.global_temper > 65536 || p_.global_mode_temper <= 0 ||
      p_.global_mode_temper > 65536 || p_.global_mode_cell_um <= 0 || p_.global_min_travel_um < 0 ||
      p_.mode_min_permille > 1000)
    throw std::invalid_argument(
        "ParticleFilter: global_temper and global_mode_temper must be in (0, 1], "
        "global_mode_cell_um > 0, global_min_travel_um >= 0, mode_min_permille <= 1000");
  if (p_.kld && (p_.kld_bin_xy_um <= 0 || p_.kld_theta_bins < 1 || p_.kld_epsilon <= 0))
    throw std::invalid_argument("ParticleFilter: bad KLD bins or epsilon");
  auto logs = [](q16_16_t a, q16_16_t* log_a, q16_16_t* log_keep) {
    *log_a = a > 0 ? Log2OfQ16(a) : fx::kLog2Zero;
    *log_keep = a < 65536 ? Log2OfQ16(65536 - a) : fx::kLog2Zero;
  };
  logs(p_.alpha_slow, &log2_alpha_slow_, &log2_keep_slow_);
  logs(p_.alpha_fast, &log2_alpha_fast_, &log2_keep_fast_);
  inv_bin_q32_ = p_.kld ? (int64_t{1} << 32) / p_.kld_bin_xy_um : 0;
  {
    size_t slots = 16;
    while (slots < 2 * static_cast<size_t>(p_.n_max)) slots *= 2;
    place_keys_.assign(slots, 0);
    place_gen_.assign(slots, 0);
    place_best_.assign(slots, 0);
    place_before_.assign(slots, 0);
    place_after_.assign(slots, 0);
  }
  if (p_.kld) {
    size_t slots = 16;
    while (slots < 2 * static_cast<size_t>(p_.n_max)) slots *= 2;
    bin_keys_.assign(slots, 0);
    bin_gen_.assign(slots, 0);
  }
}

void ParticleFilter::ResetStatistics() {
  weights_fresh_ = false;
  ess_ = static_cast<uint32_t>(ps_.size());
  last_injected_ = 0;
  averages_valid_ = false;
  global_phase_ = false;
  lost_prior_ = false;
  hold_ = 0;
  stage_ = SearchStage::kTracking;
  tracked_um_ = UINT64_MAX / 2;
  search_travel_um_ = 0;
}

void ParticleFilter::SetMotion(uint32_t t_ms, uint32_t travel_um, uint32_t turn_a32) {
  t_ms_ = t_ms;
  pending_travel_um_ = travel_um;
  pending_turn_urad_ = UradFromAngle32(static_cast<int32_t>(std::min(turn_a32, 0x7FFFFFFFu)));
  if (global_phase_)
    search_travel_um_ = std::min(search_travel_um_, 0xFFFFFFFFu - travel_um) + travel_um;
  if (stage_ == SearchStage::kTracking && tracked_um_ < UINT64_MAX / 2) tracked_um_ += travel_um;
}

void ParticleFilter::InitGaussian(const Pose& mean, int32_t sd_xy_um, int64_t sd_theta_urad,
                                  uint32_t n) {
  ps_.resize(n);
  for (uint32_t i = 0; i < n; i++) {
    const int64_t nx = (static_cast<int64_t>(rng_.Normal()) * sd_xy_um) >> 16;
    const int64_t ny = (static_cast<int64_t>(rng_.Normal()) * sd_xy_um) >> 16;
    const int64_t nt = (static_cast<int64_t>(rng_.Normal()) * sd_theta_urad) >> 16;
    ps_.x_um[i] = static_cast<int32_t>(mean.x_um + nx);
    ps_.y_um[i] = static_cast<int32_t>(mean.y_um + ny);
    ps_.theta[i] = mean.theta + static_cast<uint32_t>(Angle32FromUrad(nt));
    ps_.log_w[i] = 0;
  }
  ResetStatistics();
}

void ParticleFilter::SetParticles(const std::vector<Pose>& poses) {
  ps_.resize(poses.size());
  for (size_t i = 0; i < poses.size(); i++) {
    ps_.set_pose(i, poses[i]);
    ps_.log_w[i] = 0;
  }
  ResetStatistics();
}

void ParticleFilter::AddLogLikelihood(const q16_16_t* ll, q16_16_t best,
                                      q16_16_t typical_shortfall) {
  const size_t n = ps_.size();
  if (n == 0) return;
  q16_16_t* lw = ps_.log_w.data();
  if (p_.alpha_fast > 0 && !global_phase_ && scan_informative_) {
    // Marginal likelihood of z relative to the best attainable:
    // sum_i w_i 2^(ll_i - best) / sum_i w_i, with w_i the prior weights.
    uint64_t a = 0, b = 0;
    for (size_t i = 0; i < n; i++) {
      const int64_t e = static_cast<int64_t>(lw[i]) + ll[i] - best;
      a += fx::Exp2Neg(e < INT32_MIN ? INT32_MIN : static_cast<q16_16_t>(e));
      b += fx::Exp2Neg(lw[i]);
    }
    const q16_16_t avg = a == 0 ? -(64 << 16) : fx::Log2(a) - fx::Log2(b) + typical_shortfall;
    if (!averages_valid_) {
      w_slow_ = w_fast_ = avg;
      averages_valid_ = true;
    } else {
      w_slow_ = fx::Log2Add(w_slow_ + log2_keep_slow_, avg + log2_alpha_slow_);
      w_fast_ = fx::Log2Add(w_fast_ + log2_keep_fast_, avg + log2_alpha_fast_);
    }
  }
  // A global search tempers the likelihood, apart within and between
  // places (global_temper), so alike places keep their particles.
  if (global_phase_ && (p_.global_temper < 65536 || p_.global_mode_temper < 65536)) {
    Temper(ll, lw, &tll_);
    ll = tll_.data();
  }
  q16_16_t top = INT32_MIN;
  for (size_t i = 0; i < n; i++) {
    const int64_t v = static_cast<int64_t>(lw[i]) + ll[i];
    lw[i] = v < INT32_MIN / 2 ? INT32_MIN / 2 : static_cast<q16_16_t>(v);
    top = std::max(top, lw[i]);
  }
  const q16_16_t floor = p_.log_w_floor;
  for (size_t i = 0; i < n; i++) lw[i] = std::max(lw[i] - top, floor);
  RefreshWeights();
}

void ParticleFilter::Temper(const q16_16_t* ll, const q16_16_t* lw, std::vector<q16_16_t>* out) {
  const size_t n = ps_.size();
  out->resize(n);
  place_of_.resize(n);
  if (++place_gen_id_ == 0) {
    std::fill(place_gen_.begin(), place_gen_.end(), 0);
    place_gen_id_ = 1;
  }
  const int64_t inv = (int64_t{1} << 32) / p_.global_mode_cell_um;
  const size_t mask = place_keys_.size() - 1;
  q16_16_t top = INT32_MIN;
  for (size_t i = 0; i < n; i++) {
    top = std::max(top, ll[i]);
    const int64_t cx = (static_cast<int64_t>(ps_.x_um[i]) * inv) >> 32;
    const int64_t cy = (static_cast<int64_t>(ps_.y_um[i]) * inv) >> 32;
    const uint64_t key = ((static_cast<uint64_t>(cx) & 0xFFFFFFFFu) << 32) |
                         (static_cast<uint64_t>(cy) & 0xFFFFFFFFu);
    size_t slot = static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> 40) & mask;
    for (;;) {
      if (place_gen_[slot] != place_gen_id_) {
        place_gen_[slot] = place_gen_id_;
        place_keys_[slot] = key;
        place_best_[slot] = ll[i];
        place_before_[slot] = 0;
        place_after_[slot] = 0;
        break;
      }
      if (place_keys_[slot] == key) {
        place_best_[slot] = std::max(place_best_[slot], ll[i]);
        break;
      }
      slot = (slot + 1) & mask;
    }
    place_of_[i] = static_cast<uint32_t>(slot);
  }
  // Within a place: the tempered shortfall from its best, (*out)[i] for now.
  for (size_t i = 0; i < n; i++) {
    const uint32_t k = place_of_[i];
    const int64_t within =
        (static_cast<int64_t>(ll[i]) - place_best_[k]) * p_.global_temper / 65536;
    (*out)[i] = static_cast<q16_16_t>(within);
    place_before_[k] += fx::Exp2Neg(lw[i]);
    place_after_[k] += fx::Exp2Neg(
        static_cast<q16_16_t>(std::max<int64_t>(INT32_MIN, static_cast<int64_t>(lw[i]) + within)));
  }
  // Back to the place's old share (log2 before - log2 after, >= 0), then
  // moved by the place's best against the best of all. A place whose
  // weights all underflow keeps the plain tempered sum.
  for (size_t i = 0; i < n; i++) {
    const uint32_t k = place_of_[i];
    const int64_t between =
        (static_cast<int64_t>(place_best_[k]) - top) * p_.global_mode_temper / 65536;
    const int64_t share =
        place_after_[k] > 0 && place_before_[k] > 0
            ? static_cast<int64_t>(fx::Log2(place_before_[k])) - fx::Log2(place_after_[k])
            : 0;
    (*out)[i] =
        static_cast<q16_16_t>(std::clamp<int64_t>((*out)[i] + share + between, INT32_MIN / 2, 0));
  }
}

void ParticleFilter::RefreshWeights() {
  const size_t n = ps_.size();
  w_.resize(n);
  uint64_t s1 = 0, s2 = 0;
  for (size_t i = 0; i < n; i++) {
    const uint32_t w = fx::Exp2Neg(ps_.log_w[i]);
    w_[i] = w;
    const uint64_t w12 = w >> 20;
    s1 += w12;
    s2 += w12 * w12;
  }
  ess_ = s2 == 0 ? 0 : static_cast<uint32_t>((s1 * s1) / s2);
  weights_fresh_ = true;
}

uint32_t ParticleFilter::InjectionProbabilityQ32() const {
  const q16_16_t ref = w_slow_ - p_.injection_margin_log2;
  if (p_.alpha_fast == 0 || !averages_valid_ || w_fast_ >= ref) return 0;
  const uint64_t keep = fx::Exp2Neg(w_fast_ - ref);  // w_fast / (w_slow 2^-margin)
  const uint64_t cap = static_cast<uint64_t>(p_.injection_max) << 16;
  return static_cast<uint32_t>(std::min<uint64_t>(0xFFFFFFFFu - keep, cap));
}

q16_16_t ParticleFilter::InjectedLogWeight() const {
  if (global_phase_ || !averages_valid_) return 0;
  const int64_t excess = static_cast<int64_t>(w_slow_) - p_.injection_margin_log2 - w_fast_;
  return static_cast<q16_16_t>(
      std::min<int64_t>(0, p_.injected_log_w + 2 * std::max<int64_t>(0, excess)));
}

bool ParticleFilter::Lost() const {
  if (global_phase_ || !averages_valid_ || p_.lost_log2 <= 0 || p_.alpha_fast == 0) return false;
  return static_cast<int64_t>(w_slow_) - p_.injection_margin_log2 - w_fast_ > p_.lost_log2;
}

q16_16_t ParticleFilter::LostPriorLogWeight(const Pose& q) const {
  if (!lost_prior_) return 0;
  const int64_t cap = p_.lost_prior_cap_log2;
  // Clamped to 16 m per axis (no overflow); the cap is reached far sooner.
  const int64_t dx = std::clamp<int64_t>(int64_t{q.x_um} - prior_.x_um[0], -(1 << 24), 1 << 24);
  const int64_t dy = std::clamp<int64_t>(int64_t{q.y_um} - prior_.y_um[0], -(1 << 24), 1 << 24);
  const int64_t d2 = dx * dx + dy * dy;
  // d^2 / (2 sd^2) nats in Q16.16 bits: times log2(e) = 94548 / 65536.
  const int64_t two_var = 2 * static_cast<int64_t>(p_.lost_prior_sd_um) * p_.lost_prior_sd_um;
  const int64_t bits = d2 / two_var * 94548 + (d2 % two_var) * 94548 / two_var;
  return static_cast<q16_16_t>(-std::min(bits, cap));
}

bool ParticleFilter::ResampleDue(uint32_t p_inject) const {
  if (p_.resample_ess_ratio == 0) return true;
  const uint64_t n = ps_.size();
  if (static_cast<uint64_t>(ess_) * 65536u < n * static_cast<uint64_t>(p_.resample_ess_ratio))
    return true;
  return p_inject >= (static_cast<uint32_t>(p_.injection_force_min) << 16);
}

void ParticleFilter::Systematic(uint32_t m, ParticleSet* out) {
  // Low-variance resampler, Thrun et al., Probabilistic Robotics, Table 4.4,
  // p. 110: one random offset, then m equally spaced pointers into the
  // cumulative weights.
  const size_t n = ps_.size();
  const uint64_t total = cum_[n - 1];
  const uint64_t step = total / m;
  uint64_t u = rng_.Below64(step);
  size_t i = 0;
  for (uint32_t k = 0; k < m; k++, u += step) {
    while (cum_[i] <= u) i++;
    out->x_um.push_back(ps_.x_um[i]);
    out->y_um.push_back(ps_.y_um[i]);
    out->theta.push_back(ps_.theta[i]);
    out->log_w.push_back(0);
  }
}

uint32_t ParticleFilter::CountBins(const ParticleSet& s, size_t from) {
  if (++gen_ == 0) {
    std::fill(bin_gen_.begin(), bin_gen_.end(), 0);
    gen_ = 1;
  }
  const size_t mask = bin_keys_.size() - 1;
  uint32_t k = 0;
  for (size_t i = from; i < s.size(); i++) {
    const int64_t bx = (static_cast<int64_t>(s.x_um[i]) * inv_bin_q32_) >> 32;
    const int64_t by = (static_cast<int64_t>(s.y_um[i]) * inv_bin_q32_) >> 32;
    const uint64_t bt = (static_cast<uint64_t>(s.theta[i]) * p_.kld_theta_bins) >> 32;
    const uint64_t key = ((static_cast<uint64_t>(bx) & 0xFFFFFFu) << 40) |
                         ((static_cast<uint64_t>(by) & 0xFFFFFFu) << 16) | (bt & 0xFFFFu);
    size_t slot = static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> 40) & mask;
    for (;;) {
      if (bin_gen_[slot] != gen_) {
        bin_gen_[slot] = gen_;
        bin_keys_[slot] = key;
        k++;
        break;
      }
      if (bin_keys_[slot] == key) break;
      slot = (slot + 1) & mask;
    }
  }
  return k;
}

void ParticleFilter::ResampleCore(ResampleStats* st, uint32_t count) {
  const size_t n = ps_.size();
  if (n == 0) return;
  if (!weights_fresh_) RefreshWeights();
  cum_.resize(n);
  uint64_t c = 0;
  for (size_t i = 0; i < n; i++) {
    c += w_[i];
    cum_[i] = c;
  }
  uint32_t m = static_cast<uint32_t>(n);
  if (p_.kld) m = std::clamp(m, p_.n_min, p_.n_max);
  if (count > 0) m = count;
  scratch_.x_um.clear();
  scratch_.y_um.clear();
  scratch_.theta.clear();
  scratch_.log_w.clear();
  scratch_.reserve(p_.kld ? p_.n_max : m);
  Systematic(m, &scratch_);
  if (p_.kld && count == 0) {
    const uint32_t k = CountBins(scratch_, 0);
    st->bins = k;
    const uint32_t target =
        std::clamp(KldSampleCount(k, p_.kld_epsilon, p_.kld_z), p_.n_min, p_.n_max);
    if (target > m) {
      Systematic(target - m, &scratch_);
    } else if (target < m) {
      // Systematic thinning keeps the stratification of the sorted draw.
      const uint64_t off = rng_.Below(target);
      for (uint32_t j = 0; j < target; j++) {
        const size_t idx = static_cast<size_t>((static_cast<uint64_t>(j) * m + off) / target);
        scratch_.x_um[j] = scratch_.x_um[idx];
        scratch_.y_um[j] = scratch_.y_um[idx];
        scratch_.theta[j] = scratch_.theta[idx];
      }
      scratch_.resize(target);
    }
  }
  std::swap(ps_, scratch_);
  weights_fresh_ = false;
  ess_ = static_cast<uint32_t>(ps_.size());
}

ResampleStats ParticleFilter::ResampleNoInjection(bool force) {
  ResampleStats st;
  st.before = static_cast<uint32_t>(ps_.size());
  if (!force && !ResampleDue(0)) {
    st.after = st.before;
    last_injected_ = 0;
    return st;
  }
  ResampleCore(&st, global_phase_ && p_.kld ? p_.n_max : 0);
  EndGlobalPhaseIfTight();
  last_injected_ = 0;
  st.resampled = true;
  st.after = static_cast<uint32_t>(ps_.size());
  return st;
}

namespace {

// Weighted moments of a subset of particles (all when idx is empty), with
// Q12 weights w. Integer-only; see ComputeEstimate for the ranges.
struct Moments {
  int64_t weight = 0;
  Pose mean;
  int64_t cxx = 0, cxy = 0, cyy = 0;  // um^2
  int64_t sd_theta_urad = 0;
};

Moments WeightedMoments(const ParticleSet& ps, const std::vector<uint32_t>& w,
                        const std::vector<uint32_t>& idx) {
  Moments m;
  const size_t n = idx.empty() ? ps.size() : idx.size();
  auto at = [&idx](size_t k) { return idx.empty() ? k : static_cast<size_t>(idx[k]); };
  if (n == 0) return m;
  // Reference: the heaviest particle of the subset.
  size_t ref = at(0);
  for (size_t k = 0; k < n; k++)
    if (w[at(k)] > w[ref]) ref = at(k);
  const int64_t x0 = ps.x_um[ref], y0 = ps.y_um[ref];
  int64_t sw = 0, sx = 0, sy = 0, sc = 0, ss = 0;
  uint64_t max_d = 0;
  for (size_t k = 0; k < n; k++) {
    const size_t i = at(k);
    const int64_t dx = ps.x_um[i] - x0, dy = ps.y_um[i] - y0;
    sw += w[i];
    sx += w[i] * dx;
    sy += w[i] * dy;
    sc += static_cast<int64_t>(w[i]) * (angle32_cos(ps.theta[i]) >> 16);
    ss += static_cast<int64_t>(w[i]) * (angle32_sin(ps.theta[i]) >> 16);
    max_d = std::max<uint64_t>(max_d, static_cast<uint64_t>(dx < 0 ? -dx : dx));
    max_d = std::max<uint64_t>(max_d, static_cast<uint64_t>(dy < 0 ? -dy : dy));
  }
  m.weight = sw;
  if (sw == 0) return m;
  const int64_t mx = DivRound(sx, sw), my = DivRound(sy, sw);
  m.mean.x_um = static_cast<int32_t>(x0 + mx);
  m.mean.y_um = static_cast<int32_t>(y0 + my);
  // Circular mean heading, refined by the mean deviation from it.
  while (sc > INT32_MAX || sc < -INT32_MAX || ss > INT32_MAX || ss < -INT32_MAX) {
    sc /= 2;
    ss /= 2;
  }
  const uint32_t coarse =
      static_cast<uint32_t>(angle16_atan2(static_cast<int32_t>(ss), static_cast<int32_t>(sc)))
      << 16;
  int64_t sd = 0;
  uint64_t max_t = 0;
  for (size_t k = 0; k < n; k++) {
    const size_t i = at(k);
    const int32_t dt = static_cast<int32_t>(ps.theta[i] - coarse);
    sd += static_cast<int64_t>(w[i]) * dt;
  }
  m.mean.theta = coarse + static_cast<uint32_t>(static_cast<int32_t>(DivRound(sd, sw)));
  for (size_t k = 0; k < n; k++) {
    const int32_t dt = static_cast<int32_t>(ps.theta[at(k)] - m.mean.theta);
    max_t =
        std::max<uint64_t>(max_t, static_cast<uint64_t>(dt < 0 ? -static_cast<int64_t>(dt) : dt));
  }
  // Second moments about the mean, deviations scaled to 14 bits so that
  // Q12 weights * 2^28 * 2^18 particles stay below 2^63.
  const int s = ShiftToFit(2 * max_d + 1, 14);
  const int st = ShiftToFit(max_t + 1, 14);
  int64_t cxx = 0, cxy = 0, cyy = 0, ctt = 0;
  for (size_t k = 0; k < n; k++) {
    const size_t i = at(k);
    const int64_t dx = (ps.x_um[i] - x0 - mx) >> s;
    const int64_t dy = (ps.y_um[i] - y0 - my) >> s;
    const int64_t dt = static_cast<int64_t>(static_cast<int32_t>(ps.theta[i] - m.mean.theta)) >> st;
    cxx += w[i] * dx * dx;
    cxy += w[i] * dx * dy;
    cyy += w[i] * dy * dy;
    ctt += w[i] * dt * dt;
  }
  // Scaled back by multiplication: cxy may be negative, and a negative
  // left shift is undefined (UBSan); the product is the same value.
  const int64_t scale = int64_t{1} << (2 * s);
  m.cxx = DivRound(cxx, sw) * scale;
  m.cxy = DivRound(cxy, sw) * scale;
  m.cyy = DivRound(cyy, sw) * scale;
  // Heading: standard deviation in angle32 units, then microradians.
  const int64_t var_units = DivRound(ctt, sw);  // (angle32 >> st)^2, < 2^28
  const int64_t sd_q8 = static_cast<int64_t>(khep_isqrt64(static_cast<uint64_t>(var_units) << 16));
  const int64_t sd_a32 = std::min<int64_t>((sd_q8 << st) >> 8, INT32_MAX);
  m.sd_theta_urad = UradFromAngle32(static_cast<int32_t>(sd_a32));
  return m;
}

bool Tight(const Moments& m, const FilterParams& p) {
  const uint64_t sd_xy = khep_isqrt64(static_cast<uint64_t>(m.cxx + m.cyy));
  return sd_xy <= static_cast<uint64_t>(p.confident_sd_xy_um) &&
         m.sd_theta_urad <= p.confident_sd_theta_urad;
}

// Moments of the whole set with equal weights: for the callers that run
// right after a resampling (CloudTight, StartLostPrior).
Moments EqualWeightMoments(const ParticleSet& ps) {
  const std::vector<uint32_t> w(ps.size(), 4096), all;
  return WeightedMoments(ps, w, all);
}

// The heaviest cluster among the particles not yet taken: cells of `cell`
// um, the heaviest cell's weighted mean, every particle not taken within one
// cell of it. Empty when no particle is left.
std::vector<uint32_t> HeaviestCluster(const ParticleSet& ps, const std::vector<uint32_t>& w,
                                      const std::vector<uint8_t>& taken, int64_t cell) {
  const size_t n = ps.size();
  const int64_t inv = (int64_t{1} << 32) / cell;
  std::vector<uint64_t> keys(n);
  std::vector<uint32_t> order;
  order.reserve(n);
  for (size_t i = 0; i < n; i++) {
    const int64_t cx = (static_cast<int64_t>(ps.x_um[i]) * inv) >> 32;
    const int64_t cy = (static_cast<int64_t>(ps.y_um[i]) * inv) >> 32;
    keys[i] = ((static_cast<uint64_t>(cx) & 0xFFFFFFFFu) << 32) |
              (static_cast<uint64_t>(cy) & 0xFFFFFFFFu);
    if (!taken[i]) order.push_back(static_cast<uint32_t>(i));
  }
  std::vector<uint32_t> near;
  if (order.empty()) return near;
  std::sort(order.begin(), order.end(), [&keys](uint32_t a, uint32_t b) {
    return keys[a] != keys[b] ? keys[a] < keys[b] : a < b;
  });
  const size_t m = order.size();
  size_t best_begin = 0, best_end = 0;
  uint64_t best_w = 0;
  for (size_t b = 0; b < m;) {
    size_t end = b;
    uint64_t sum = 0;
    while (end < m && keys[order[end]] == keys[order[b]]) sum += w[order[end++]];
    if (sum > best_w || best_end == 0) {
      best_w = sum;
      best_begin = b;
      best_end = end;
    }
    b = end;
  }
  const std::vector<uint32_t> seed(order.begin() + static_cast<std::ptrdiff_t>(best_begin),
                                   order.begin() + static_cast<std::ptrdiff_t>(best_end));
  const Moments c = WeightedMoments(ps, w, seed);
  for (size_t i = 0; i < n; i++) {
    if (taken[i]) continue;
    const int64_t dx = ps.x_um[i] - c.mean.x_um, dy = ps.y_um[i] - c.mean.y_um;
    if (dx * dx + dy * dy <= cell * cell) near.push_back(static_cast<uint32_t>(i));
  }
  return near;
}

}  // namespace

bool ParticleFilter::CloudTight() const { return Tight(EqualWeightMoments(ps_), p_); }

Pose ParticleFilter::CloudMean() const { return EqualWeightMoments(ps_).mean; }

bool ParticleFilter::GlobalSearchDone() const {
  if (!global_phase_ || search_travel_um_ < static_cast<uint32_t>(p_.global_min_travel_um) ||
      !weights_fresh_)
    return false;
  std::vector<uint32_t> w(ps_.size());
  for (size_t i = 0; i < ps_.size(); i++) w[i] = w_[i] >> 20;
  const std::vector<uint32_t> all;
  return Tight(WeightedMoments(ps_, w, all), p_);
}

void ParticleFilter::StartLostPrior() {
  lost_prior_ = p_.lost_prior_cap_log2 > 0 && p_.lost_prior_sd_um > 0 && ps_.size() > 0;
  if (!lost_prior_) return;
  prior_left_ = p_.lost_prior_updates;
  prior_.resize(1);
  prior_.set_pose(0, EqualWeightMoments(ps_).mean);
  prior_.log_w[0] = 0;
}

Estimate ParticleFilter::ComputeEstimate(uint32_t t_ms) const {
  Estimate e;
  e.t_ms = t_ms;
  e.particles = static_cast<uint32_t>(ps_.size());
  e.ess = ess_;
  e.injected = last_injected_;
  const size_t n = ps_.size();
  if (n == 0) return e;
  // Weights as Q12 (particles below 2^-12 of the best are ignored).
  std::vector<uint32_t> w(n);
  for (size_t i = 0; i < n; i++) w[i] = fx::Exp2Neg(ps_.log_w[i]) >> 20;
  const std::vector<uint32_t> all;
  Moments m = WeightedMoments(ps_, w, all);
  const int64_t total = m.weight;
  e.modes = 1;
  if (!Tight(m, p_)) {
    // A spread or multimodal cloud: the estimate is the heaviest cluster,
    // as AMCL reports its best cluster. The clusters after it, found the
    // same way among the particles left, count as modes if heavy enough.
    std::vector<uint8_t> taken(n, 0);
    std::vector<uint32_t> near = HeaviestCluster(ps_, w, taken, p_.cluster_cell_um);
    m = WeightedMoments(ps_, w, near);
    e.modes = 0;
    Moments c = m;
    for (int k = 0; k < 3 && !near.empty(); k++) {
      if (k > 0) c = WeightedMoments(ps_, w, near);
      if (c.weight * 1000 < total * static_cast<int64_t>(p_.mode_min_permille)) break;
      e.modes++;
      for (uint32_t i : near) taken[i] = 1;
      if (k < 2) near = HeaviestCluster(ps_, w, taken, p_.cluster_cell_um);
    }
  }
  e.mean = m.mean;
  e.cov_xx_um2 = m.cxx;
  e.cov_xy_um2 = m.cxy;
  e.cov_yy_um2 = m.cyy;
  e.var_theta_urad2 = m.sd_theta_urad * m.sd_theta_urad;
  e.cluster_permille = total > 0 ? static_cast<uint32_t>(m.weight * 1000 / total) : 0;
  e.stage = stage_;
  e.confident = Tight(m, p_) && e.cluster_permille >= p_.confident_cluster_permille &&
                e.modes <= 1 && InjectionProbabilityQ32() == 0 && stage_ == SearchStage::kTracking;
  return e;
}

uint64_t ParticleFilter::Hash() const {
  uint64_t h = 0xCBF29CE484222325ull;
  auto mix32 = [&h](uint32_t v) {
    for (int b = 0; b < 4; b++) {
      h ^= (v >> (8 * b)) & 0xFFu;
      h *= 0x100000001B3ull;
    }
  };
  mix32(static_cast<uint32_t>(ps_.size()));
  for (size_t i = 0; i < ps_.size(); i++) {
    mix32(static_cast<uint32_t>(ps_.x_um[i]));
    mix32(static_cast<uint32_t>(ps_.y_um[i]));
    mix32(ps_.theta[i]);
    mix32(static_cast<uint32_t>(ps_.log_w[i]));
  }
  return h;
}

}  // namespace khep::localisation
