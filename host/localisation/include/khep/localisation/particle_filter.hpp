// A fixed-point Monte Carlo localisation filter (Thrun et al., Probabilistic
// Robotics, chapter 8) that is generic in its models: it takes a motion
// model and a measurement model as arguments, the way AMCL does, and never
// knows which sensors the robot has.
//
//   Predict(motion, u)   motion.Apply(u, &particles, &rng)
//   Correct(sensor, z)   best = sensor.LogLikelihood(z, particles, out):
//                        per-particle log2 p(z | x_i) (Q16.16) and the best
//                        value any pose could score for z
//   Resample(sampler)    sampler.Sample(&rng) -> Pose, uniform over free
//                        space (global localisation and injection)
//
// What it does with them:
//  - log-domain weights (base 2, Q16.16), renormalised so the best particle
//    holds 0 after every correction;
//  - selective resampling: only when the effective sample size
//    N_eff = (sum w)^2 / sum w^2 drops below resample_ess_ratio * N (Doucet,
//    Godsill and Andrieu, Statistics and Computing 10, 2000), or when
//    injection is due;
//  - the low-variance (systematic) resampler, O(N) (Thrun et al., Table 4.4,
//    p. 110);
//  - KLD-sampling of the particle count (kld.hpp) with bins scaled to a
//    small arena (default 20 mm x 20 mm x 10 deg). Fox draws until the bound
//    is met; with a systematic resampler the count is settled around it
//    instead: resample the current count, count the occupied bins k of the
//    new set, then top up with a second systematic pass or thin it
//    systematically to clamp(n(k), n_min, n_max). Both passes are unbiased,
//    and the cost stays O(N);
//  - augmented MCL (Thrun et al., Table 8.3, p. 258): short- and long-term
//    averages of the measurement likelihood (alpha_fast, alpha_slow) and,
//    while the short one is below the long one, each resampled particle is
//    replaced with probability max(0, 1 - w_fast / w_slow) by a pose from
//    the sampler, capped at injection_max so the weighted set can still
//    gather around a good injected pose; while injecting, the set is
//    resampled to n_max particles (a lost filter needs coverage, which the
//    KLD count of a collapsed cloud would not give). The averaged likelihood is taken
//    relative to the sensor's best attainable value, so a reading that is
//    merely less informative (an IR sensor near a wall) does not look like
//    being lost. AMCL instead restarts both averages after every injection
//    (restart_after_injection), which injects only once per drop. After a
//    global initialisation the averages start only once the cloud has
//    gathered (within the confidence bounds): averaging the likelihood of a
//    uniform cloud would set w_slow so low that a later wrong convergence
//    could never trigger injection; until then the count stays at n_max;
//  - lost (w_fast far below the band): a local search around the estimate
//    first (a slide), a global one only after a stretch of travel without
//    recovery (a kidnap); a global search keeps each place's share of the
//    weight apart (SearchStage, local_* and global_* parameters);
//  - a pose estimate: weighted mean, circular mean heading and covariance of
//    the cloud or, when it is spread, of its heaviest cluster; the number of
//    modes; and a confidence flag.
//
// Determinism: all arithmetic is integer and every random draw comes from
// the filter's own seeded Rng, so the same inputs and seed give bit-identical
// particles on every target (Hash() checks it).
#pragma once

#include <khep/fixed.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <type_traits>
#include <utility>
#include <vector>

#include "khep/localisation/particles.hpp"
#include "khep/localisation/rng.hpp"

namespace khep::localisation {

struct FilterParams {
  uint64_t seed = 1;
  // Particle count bounds; with kld off the count stays as initialised.
  uint32_t n_min = 100;
  uint32_t n_max = 5000;
  bool kld = true;
  q16_16_t kld_epsilon = 3277;  // 0.05
  q16_16_t kld_z = 152452;      // 2.3263, the upper 1 % normal quantile
  int32_t kld_bin_xy_um = 20000;
  uint32_t kld_theta_bins = 36;  // 10 deg
  // Resample when N_eff < ratio * N (Q16.16; 0.5). Zero means always.
  q16_16_t resample_ess_ratio = 32768;
  // Augmented MCL averaging rates (Q16.16); alpha_fast == 0 disables
  // injection. AMCL's suggested values.
  q16_16_t alpha_slow = 66;    // 0.001
  q16_16_t alpha_fast = 6554;  // 0.1
  // Injection forces a resampling (even with a high N_eff) once its
  // probability reaches this (Q16.16; 0.01); below it, injection happens only
  // when the filter resamples anyway.
  q16_16_t injection_force_min = 655;
  // Largest injection probability per resampling (Q16.16; 0.1). Every
  // injection forces a resampling, which resets the weights the good
  // particles had earned; a large cap lets a few updates of a false alarm
  // replace most of a correct cloud.
  q16_16_t injection_max = 6554;
  // Dead band: inject only while w_fast < w_slow * 2^-margin, with
  // probability 1 - w_fast / (w_slow 2^-margin) (Q16.16 bits; 1.5 bits). The
  // short-term average of a filter that is tracking well still dips below
  // the long one by chance; without the band each dip replaces good
  // particles (and sets the budget to n_max).
  q16_16_t injection_margin_log2 = 98304;
  // AMCL's variant: restart both averages after an injection.
  bool restart_after_injection = false;
  // Lost: once w_fast lies this far below the injection band (Q16.16 bits;
  // 0.5, i.e. w_fast < w_slow 2^-2), half the cloud is replaced by the
  // sampler's poses and the filter searches as after a global start (full
  // budget, global_injection, averages restarted once gathered). 0 = never.
  // Augmented MCL's trickle of injected poses is enough for a cloud that is
  // merely a little off; after a kidnap it only ever offers a few poses at
  // a time, and a wrong one that fits a few scans takes over.
  q16_16_t lost_log2 = 32768;
  // Prior on where a lost robot is: the poses drawn when the filter counts
  // as lost start with a log-weight of -min(cap, d^2 / (2 sd^2)) nats (as
  // bits), d the distance from the lost cloud's mean. A loss is far more
  // often an estimate that slid along a wall (a straight wall says nothing
  // along it) than a kidnap, and in a rectangle, or any arena with alike
  // corners, the scan alone cannot tell the near corner from the far ones:
  // without a prior the search settles in whichever the first scans favour
  // (box world: the diagonally opposite corner, heading 180 deg off). The
  // cap keeps far places in the running, so a real kidnap is still found
  // once the readings disagree with the near ones (Mixture MCL weights
  // such samples by the prior belief for the same reason). cap 0 = none,
  // the default: measured (host/localisation/README.md, "Open arenas"), the
  // prior gives more and better drop-offs in arenas with alike corners but
  // slower recovery from a real kidnap (khep-loc-eval, 30 seeds: 25 of 30
  // within 60 s against 29 of 30), and the kidnap target comes first until
  // the prior can tell a kidnap from a slide. 3 << 16 turns it on.
  int32_t lost_prior_sd_um = 150000;
  q16_16_t lost_prior_cap_log2 = 0;
  // ...and that share of them (Q16.16; 0.5) is drawn around the prior
  // (sampler.SampleNear: lost_prior_sd_um per axis, lost_local_sd_theta_urad),
  // the rest over the whole map: a weight alone cannot favour the near
  // place if no drawn pose there fits the scan as well as one far away.
  q16_16_t lost_local_share = 32768;
  int64_t lost_local_sd_theta_urad = 523599;  // 30 deg
  // The prior holds for this many updates of the search (0: all of it);
  // a search still going by then is treated as a kidnap: poses anywhere,
  // at no handicap.
  uint32_t lost_prior_updates = 25;
  // Lost, first stage: a slide, not a kidnap. A loss is far more often an
  // estimate that slid along a wall than a robot carried elsewhere, so the
  // filter first searches near where it was: every update, local_injection
  // (Q16.16; 0.25) of the resampled cloud is replaced by poses drawn around
  // the estimate at the loss (moved on by the odometry), the rest of the old
  // cloud kept. The draws' spread grows with the robot time t since the
  // search began: local_sd_xy_um + local_sd_xy_growth_um_s * t, up to
  // local_sd_xy_max_um, and the same for the heading (the caps well short of
  // the other end of a room or a half turn, where an alike place may be).
  // The readings count as explained once no injection has been due (w_fast
  // back inside the band) over local_verify_um of travel, with no draws
  // meanwhile: a slide recovered. Once the robot has travelled
  // local_search_travel_um or turned local_search_turn_urad during the local
  // search without that (SetMotion; travel while the scans say nothing,
  // SetScanInformative, does not count), the search goes global as after a
  // kidnap. A loss within local_forget_travel_um of tracking after a
  // recovery continues the same search (its travel, its clock): a wrong
  // nearby place that fitted for a moment is not a slide recovered, and
  // after a kidnap the local search would otherwise start again at every
  // loss and never go global. local_search_travel_um 0: no local stage (a
  // loss goes global at once).
  int32_t local_search_travel_um = 300000;
  int32_t local_verify_um = 50000;
  int32_t local_forget_travel_um = 1000000;
  int64_t local_search_turn_urad = 6283185;  // one turn
  q16_16_t local_injection = 16384;
  int32_t local_sd_xy_um = 20000;
  int32_t local_sd_xy_growth_um_s = 40000;
  int32_t local_sd_xy_max_um = 150000;
  int64_t local_sd_theta_urad = 87266;            // 5 deg
  int64_t local_sd_theta_growth_urad_s = 174533;  // 10 deg/s
  int64_t local_sd_theta_max_urad = 785398;       // 45 deg
  // Global stage (an unknown start, or a local search that failed). Each
  // update's likelihood is sharp: a uniform cloud collapses onto whichever
  // of several alike places the first scans favour, because the place whose
  // few particles happen to sit nearer its best pose outscores the other by
  // a fraction of a bit every update until both have gathered, and that
  // compounds. While searching, each place (a cell of global_mode_cell_um)
  // keeps its own share of the weight, as the mixture tracking of Vermaak,
  // Doucet and Perez (ICCV 2003) keeps each mode's: within a place the
  // particles are weighted by their shortfall from the place's best
  // particle, scaled by global_temper, and renormalised to the place's old
  // share; the share then moves by the place's best's shortfall from the
  // best of all, scaled by global_mode_temper (Q16.16, exponents below 1;
  // 65536 = none). So the weight moves between places by how well each can
  // fit the readings, not by how well its few particles happen to sit yet;
  // a place that keeps fitting worse still loses (4 bits an update are 1).
  // Resampling waits for N_eff (the search's injection alone does not force
  // it), and the search ends (and the estimate may be confident) only once
  // the cloud is tight and the robot has travelled global_min_travel_um
  // since it began.
  q16_16_t global_temper = 32768;       // 0.5
  q16_16_t global_mode_temper = 16384;  // 0.25
  int32_t global_mode_cell_um = 100000;
  int32_t global_min_travel_um = 150000;
  // A mode (Estimate::modes) is a cluster (cluster_cell_um) holding at least
  // this share of the weight.
  uint32_t mode_min_permille = 100;
  // After an injection the count stays at n_max for this many updates: the
  // injected poses form several small clusters, and KLD would cut the set
  // back to n_min as soon as one of them looks best, before the next walls
  // have told them apart.
  uint32_t search_hold_updates = 100;
  // Injection probability per resampling while a global start is still
  // gathering (Q16.16; 0.05): the uniform cloud is sparse (5000 particles
  // over 10^5 pose bins of a 1 m^2 arena), so it keeps drawing poses that
  // agree with the scan, and a place that the first readings happened to
  // favour does not win by default.
  q16_16_t global_injection = 3277;
  // Log-weight an injected particle starts with, against 0 for the
  // resampled ones (Q16.16 bits; -8), raised by 2 bits for every bit that
  // w_fast lies below the injection band (up to 0), and 0 while a global
  // start gathers. The sampler may pick poses that fit the current scan
  // (ScanGuidedSampler); without a handicap one scan that a slightly biased
  // cloud explains worse than usual (a corner, a sensor's gain) would hand
  // the estimate to them at once. The deeper the drop, the likelier the
  // robot really is lost and the smaller the handicap, so a kidnap is still
  // answered within a few updates. (Mixture MCL weights such samples by
  // the prior belief for the same reason.)
  q16_16_t injected_log_w = -(8 << 16);
  // Where augmented MCL's poses are drawn while tracking: around the
  // resampled particle each one replaces (this spread per axis and in
  // heading), not over the whole map. A dip below the band while tracking
  // is far more often a slide than a kidnap, and a scan-guided pose drawn
  // anywhere can fit the scan of the moment at an alike place better than
  // the slid cloud does: in two alike rooms (tworooms, tuning seed 102) it
  // took the estimate 0.4 m and then 1.3 m away in single updates, and the
  // local search then began at the wrong place. A real kidnap still drops
  // w_fast below lost_log2, and the staged search (local, then global)
  // follows. 0: anywhere (AMCL's recovery).
  int32_t tracking_injection_sd_xy_um = 100000;
  int64_t tracking_injection_sd_theta_urad = 523599;  // 30 deg
  // Log-weights are floored here (Q16.16, bits below the best particle).
  q16_16_t log_w_floor = -(60 << 16);
  // Confidence: position standard deviation sqrt(var x + var y) and heading
  // standard deviation of the estimate's cluster at most these, the cluster
  // holding at least confident_cluster_permille of the weight, and no
  // injection due.
  int32_t confident_sd_xy_um = 30000;
  int64_t confident_sd_theta_urad = 174533;  // 10 deg
  uint32_t confident_cluster_permille = 900;
  // A cloud wider than the confidence bounds is summarised by its heaviest
  // cluster: particles within this distance of the heaviest cell's mean
  // (cells of the same size).
  int32_t cluster_cell_um = 40000;
};

// What the filter is doing (Estimate::stage).
enum class SearchStage : uint8_t {
  kTracking = 0,  // the cloud explains the readings (augmented MCL's trickle aside)
  kLocal = 1,     // lost: searching near where the robot was (a slide)
  kGlobal = 2,    // searching the whole map: an unknown start, or a local search that failed
};
// "tracking", "local", "global".
const char* SearchStageName(SearchStage s);

// How the losses ended since the filter was made (ParticleFilter::recovery()).
struct RecoveryCounts {
  uint32_t local_searches = 0;    // losses searched near the estimate first (a loss soon
                                  // after a recovery continues that search, counted again)
  uint32_t slides_recovered = 0;  // local searches that explained the readings again
  uint32_t global_searches = 0;   // local searches that went global (or losses, without one)
};

// The filter's output for the task layer.
struct Estimate {
  uint32_t t_ms = 0;  // robot time of the last update
  // Weighted mean position and circular-mean heading of the whole cloud,
  // or of its heaviest cluster when the cloud is wider than the confidence
  // bounds (then cluster_permille < 1000).
  Pose mean;
  // Covariance of x and y (um^2) and the heading variance (urad^2).
  int64_t cov_xx_um2 = 0, cov_xy_um2 = 0, cov_yy_um2 = 0;
  int64_t var_theta_urad2 = 0;
  uint32_t particles = 0;
  uint32_t ess = 0;               // effective sample size after the last correction
  uint32_t injected = 0;          // particles injected by the last resampling
  uint32_t cluster_permille = 0;  // share of the weight the estimate stands for
  // Clusters holding at least mode_min_permille of the weight (1 for a
  // tight cloud; counted up to 3). More than one: places the readings have
  // not yet told apart.
  uint32_t modes = 0;
  SearchStage stage = SearchStage::kTracking;
  bool confident = false;
};

// What the last Resample() did.
struct ResampleStats {
  bool resampled = false;
  uint32_t before = 0, after = 0;
  uint32_t bins = 0;  // KLD bins occupied (0 with kld off)
  uint32_t injected = 0;
};

class ParticleFilter {
 public:
  explicit ParticleFilter(const FilterParams& params = {});

  const FilterParams& params() const { return p_; }
  const ParticleSet& particles() const { return ps_; }
  Rng& rng() { return rng_; }

  // A Gaussian cloud of n particles around a pose (equal weights).
  void InitGaussian(const Pose& mean, int32_t sd_xy_um, int64_t sd_theta_urad, uint32_t n);
  // n particles uniform over the sampler's space (global localisation).
  template <class Sampler>
  void InitUniform(const Sampler& sampler, uint32_t n) {
    ps_.resize(n);
    for (uint32_t i = 0; i < n; i++) {
      ps_.set_pose(i, sampler.Sample(&rng_));
      ps_.log_w[i] = 0;
    }
    ResetStatistics();
    global_phase_ = true;
    stage_ = SearchStage::kGlobal;
  }
  // Set particles directly (tests, replays); weights 0.
  void SetParticles(const std::vector<Pose>& poses);

  template <class Motion>
  void Predict(const Motion& motion, const typename Motion::Input& u) {
    motion.Apply(u, &ps_, &rng_);
    if (lost_prior_ || stage_ == SearchStage::kLocal) motion.Apply(u, &prior_, &rng_);
  }
  // The robot time of the coming update and the motion since the last one
  // (travel in um, turn as the absolute angle32 difference): the clock of the
  // local search's spread and the travel its stages are measured in. A caller
  // that never calls it has a local search that never goes global by travel.
  void SetMotion(uint32_t t_ms, uint32_t travel_um, uint32_t turn_a32);

  template <class Sensor>
  void Correct(const Sensor& sensor, const typename Sensor::Input& z) {
    ll_.resize(ps_.size());
    const q16_16_t best = sensor.LogLikelihood(z, ps_, ll_.data());
    AddLogLikelihood(ll_.data(), best, sensor.TypicalShortfall(z));
  }
  // The model-independent half of Correct(): fold per-particle
  // log-likelihoods (Q16.16 base 2, <= best) into the weights. The
  // augmented-MCL averages take the marginal likelihood relative to
  // best - typical_shortfall (what a pose at the truth typically scores).
  void AddLogLikelihood(const q16_16_t* ll, q16_16_t best, q16_16_t typical_shortfall = 0);

  // Selective resampling (or forced), KLD count, augmented-MCL injection.
  template <class Sampler>
  ResampleStats Resample(const Sampler& sampler, bool force = false) {
    ResampleStats st;
    st.before = static_cast<uint32_t>(ps_.size());
    if (hold_ > 0) hold_--;
    if (lost_prior_ && p_.lost_prior_updates > 0 && --prior_left_ == 0) lost_prior_ = false;
    if (!scan_informative_) {
      // Nothing to guide an injection: resample only (keeping the search
      // budget while a search is on), no injection, no lost decision.
      last_injected_ = 0;
      if (!force && !ResampleDue(0)) {
        st.after = st.before;
        return st;
      }
      ResampleCore(&st, (global_phase_ || hold_ > 0) && p_.kld ? p_.n_max : 0);
      EndGlobalPhaseIfTight();
      st.resampled = true;
      st.after = static_cast<uint32_t>(ps_.size());
      return st;
    }
    if (stage_ == SearchStage::kLocal) {
      const uint32_t travel_um = pending_travel_um_;
      local_travel_um_ += travel_um;
      local_turn_urad_ += pending_turn_urad_;
      pending_travel_um_ = 0;
      pending_turn_urad_ = 0;
      if (!InBand()) {
        verified_um_ = 0;
        if (LocalSearchSpent()) {
          recovery_.global_searches++;
          StartGlobalSearch(&st, sampler);
        } else {
          LocalSearch(&st, sampler);
        }
        return st;
      }
      verified_um_ += travel_um;
      if (verified_um_ < static_cast<uint64_t>(p_.local_verify_um)) {
        // Explained for now: no draws while the next readings check it.
        last_injected_ = 0;
        if (!force && !ResampleDue(0)) {
          st.after = st.before;
          return st;
        }
        ResampleCore(&st, p_.kld ? p_.n_max : 0);
        st.resampled = true;
        st.after = static_cast<uint32_t>(ps_.size());
        return st;
      }
      // The cloud has explained the readings over local_verify_um: a slide,
      // recovered.
      stage_ = SearchStage::kTracking;
      recovery_.slides_recovered++;
      tracked_um_ = 0;
      hold_ = p_.search_hold_updates;
    }
    if (Lost()) {
      if (p_.local_search_travel_um > 0) {
        // Far below the band: search near the estimate first.
        stage_ = SearchStage::kLocal;
        verified_um_ = 0;
        recovery_.local_searches++;
        if (tracked_um_ >= static_cast<uint64_t>(p_.local_forget_travel_um)) {
          local_travel_um_ = 0;
          local_turn_urad_ = 0;
          local_since_ms_ = t_ms_;
        }
        ResampleCore(&st, p_.kld ? p_.n_max : 0);
        prior_.resize(1);
        prior_.set_pose(0, CloudMean());
        prior_.log_w[0] = 0;
        LocalSearch(&st, sampler, false);
        return st;
      }
      recovery_.global_searches++;
      StartGlobalSearch(&st, sampler);
      return st;
    }
    const uint32_t p_inject = global_phase_ ? static_cast<uint32_t>(p_.global_injection) << 16
                                            : InjectionProbabilityQ32();
    // While searching globally only N_eff calls for a resampling: one every
    // update (the search's own injection would force it) thins a uniform
    // cloud onto one of several alike places within a few updates.
    if (!force && !ResampleDue(global_phase_ ? 0 : p_inject) && !GlobalSearchDone()) {
      st.after = st.before;
      last_injected_ = 0;
      return st;
    }
    // While injecting or still gathering after a global start, the filter is
    // searching: use the full particle budget (with KLD off the count stays
    // fixed). KLD would shrink a uniform cloud as resampling thins it, and
    // the smaller set thins faster: it collapses onto one place within a
    // second or two, before the readings have told the places apart.
    ResampleCore(&st, (p_inject > 0 || global_phase_ || hold_ > 0) && p_.kld ? p_.n_max : 0);
    EndGlobalPhaseIfTight();
    if (p_inject > 0) {
      const q16_16_t lw = InjectedLogWeight();
      for (size_t i = 0; i < ps_.size(); i++) {
        if (rng_.Next() < p_inject) {
          const Pose q = lost_prior_ ? DrawSearchPose(sampler) : DrawInjectedPose(sampler, i);
          ps_.set_pose(i, q);
          ps_.log_w[i] = lost_prior_ ? LostPriorLogWeight(q) : lw;
          st.injected++;
        }
      }
      if (st.injected > 0) hold_ = p_.search_hold_updates;
      if (st.injected > 0 && p_.restart_after_injection) RestartAverages();
    }
    last_injected_ = st.injected;
    st.resampled = true;
    st.after = static_cast<uint32_t>(ps_.size());
    return st;
  }
  // Whether the next scan(s) can tell places apart, as the caller (who knows
  // the sensors) judges it; true until said otherwise. A scan in which no
  // sensor sees anything (open floor beyond the IR's reach) fits every pose
  // in the open alike: injected poses drawn for it would be spread over all
  // of the open floor, with nothing to prefer the right one, and a cloud
  // that expected a wall nearby scores low for a reason that says little
  // about being lost. While false: Correct() still weights the particles
  // (a cloud expecting a wall that is not there loses those particles), but
  // the augmented-MCL averages are left as they are, and Resample() injects
  // nothing and does not declare the filter lost (it resamples as
  // ResampleNoInjection does). Filters that never call this are unchanged.
  void SetScanInformative(bool informative) { scan_informative_ = informative; }
  bool scan_informative() const { return scan_informative_; }
  // Resample without injection (no sampler needed).
  ResampleStats ResampleNoInjection(bool force = false);
  // The log-weight injected particles start with now (see injected_log_w).
  q16_16_t InjectedLogWeight() const;
  // Whether the averages say the filter is lost (see lost_log2).
  bool Lost() const;
  // The start log-weight of a pose drawn while searching after a loss (see
  // lost_prior_sd_um); 0 when there is no prior.
  q16_16_t LostPriorLogWeight(const Pose& q) const;

  // Effective sample size of the current weights.
  uint32_t Ess() const { return ess_; }
  // Probability (Q0.32) that a resampled particle is replaced now.
  uint32_t InjectionProbabilityQ32() const;
  // log2 of the short/long-term likelihood averages (Q16.16), and whether
  // they have been initialised since the last (re)start.
  q16_16_t w_slow_log2() const { return w_slow_; }
  q16_16_t w_fast_log2() const { return w_fast_; }
  bool averages_valid() const { return averages_valid_; }
  bool global_phase() const { return global_phase_; }
  SearchStage stage() const { return stage_; }
  const RecoveryCounts& recovery() const { return recovery_; }

  Estimate ComputeEstimate(uint32_t t_ms) const;
  // FNV-1a 64 over the particle count and every particle's x, y, theta and
  // log-weight as little-endian bytes: equal on every target iff the sets
  // are bit-identical.
  uint64_t Hash() const;

 private:
  bool ResampleDue(uint32_t p_inject) const;
  // Resample to the KLD count, or to exactly `count` particles when > 0.
  void ResampleCore(ResampleStats* st, uint32_t count = 0);
  void RefreshWeights();  // w_ and ess_ from log_w
  // The global search's split log-likelihood (global_temper) into *out.
  // ll: the update's log-likelihoods, lw the log-weights before it; *out
  // gets what to add to lw instead of ll.
  void Temper(const q16_16_t* ll, const q16_16_t* lw, std::vector<q16_16_t>* out);
  void ResetStatistics();
  bool CloudTight() const;  // the whole cloud within the confidence bounds
  // A search ends once the whole cloud is tight (and with it the prior),
  // and the robot has travelled global_min_travel_um since it began.
  void EndGlobalPhaseIfTight() {
    if (global_phase_ && search_travel_um_ >= static_cast<uint32_t>(p_.global_min_travel_um) &&
        CloudTight()) {
      global_phase_ = false;
      lost_prior_ = false;
      stage_ = SearchStage::kTracking;
    }
  }
  // Whether a global search could end now (travelled enough, the weighted
  // cloud tight): a resampling is then due, since N_eff stays high once
  // the particles agree and the search would otherwise never end.
  bool GlobalSearchDone() const;
  Pose CloudMean() const;  // equal-weight mean of ps_ (after a resampling)
  // w_fast within the injection band below w_slow (no injection due).
  bool InBand() const {
    return averages_valid_ && static_cast<int64_t>(w_fast_) >=
                                  static_cast<int64_t>(w_slow_) - p_.injection_margin_log2;
  }
  bool LocalSearchSpent() const {
    return local_travel_um_ >= static_cast<uint64_t>(p_.local_search_travel_um) ||
           local_turn_urad_ >= p_.local_search_turn_urad;
  }
  // The lost path as after a global start: keep half the cloud in case it
  // was right after all, the rest drawn by DrawSearchPose, weighted by
  // their distance from it (lost_prior_sd_um).
  template <class Sampler>
  void StartGlobalSearch(ResampleStats* st, const Sampler& sampler) {
    ResampleCore(st, p_.kld ? p_.n_max : 0);
    StartLostPrior();
    for (size_t i = 0; i < ps_.size(); i++) {
      if (rng_.Next() < 0x80000000u) {
        const Pose q = DrawSearchPose(sampler);
        ps_.set_pose(i, q);
        ps_.log_w[i] = LostPriorLogWeight(q);
        st->injected++;
      }
    }
    global_phase_ = true;
    stage_ = SearchStage::kGlobal;
    search_travel_um_ = 0;
    averages_valid_ = false;
    last_injected_ = st->injected;
    st->resampled = true;
    st->after = static_cast<uint32_t>(ps_.size());
  }
  // One update of the local search: resample (unless just done), then
  // replace local_injection of the particles by poses near prior_[0].
  template <class Sampler>
  void LocalSearch(ResampleStats* st, const Sampler& sampler, bool resample = true) {
    if (resample) ResampleCore(st, p_.kld ? p_.n_max : 0);
    const uint64_t dt_ms = static_cast<uint32_t>(t_ms_ - local_since_ms_);
    const int32_t sd_xy = static_cast<int32_t>(std::min<uint64_t>(
        static_cast<uint64_t>(p_.local_sd_xy_max_um),
        static_cast<uint64_t>(p_.local_sd_xy_um) + p_.local_sd_xy_growth_um_s * dt_ms / 1000));
    const int64_t sd_th =
        std::min<int64_t>(p_.local_sd_theta_max_urad,
                          p_.local_sd_theta_urad +
                              p_.local_sd_theta_growth_urad_s * static_cast<int64_t>(dt_ms) / 1000);
    Pose c;
    c.x_um = prior_.x_um[0];
    c.y_um = prior_.y_um[0];
    c.theta = prior_.theta[0];
    const uint32_t p_local = static_cast<uint32_t>(p_.local_injection) << 16;
    for (size_t i = 0; i < ps_.size(); i++) {
      if (rng_.Next() < p_local) {
        Pose q;
        if constexpr (HasSampleNear<Sampler>::value) {
          q = sampler.SampleNear(c, sd_xy, sd_th, &rng_);
        } else {
          q = sampler.Sample(&rng_);
        }
        ps_.set_pose(i, q);
        ps_.log_w[i] = 0;
        st->injected++;
      }
    }
    hold_ = p_.search_hold_updates;
    last_injected_ = st->injected;
    st->resampled = true;
    st->after = static_cast<uint32_t>(ps_.size());
  }
  // A pose for the search after a loss: near the prior (lost_local_share)
  // or anywhere. A sampler without SampleNear only ever draws anywhere.
  template <class Sampler>
  Pose DrawSearchPose(const Sampler& sampler) {
    if constexpr (HasSampleNear<Sampler>::value) {
      if (lost_prior_ && rng_.Next() < static_cast<uint32_t>(p_.lost_local_share) << 16) {
        Pose c;
        c.x_um = prior_.x_um[0];
        c.y_um = prior_.y_um[0];
        c.theta = prior_.theta[0];
        return sampler.SampleNear(c, p_.lost_prior_sd_um, p_.lost_local_sd_theta_urad, &rng_);
      }
    }
    return sampler.Sample(&rng_);
  }
  // A pose injected while tracking or searching globally (augmented MCL):
  // while tracking, near particle i, the resampled pose it replaces
  // (tracking_injection_sd_*), else anywhere.
  template <class Sampler>
  Pose DrawInjectedPose(const Sampler& sampler, size_t i) {
    if constexpr (HasSampleNear<Sampler>::value) {
      if (!global_phase_ && p_.tracking_injection_sd_xy_um > 0) {
        return sampler.SampleNear(ps_.pose(i), p_.tracking_injection_sd_xy_um,
                                  p_.tracking_injection_sd_theta_urad, &rng_);
      }
    }
    return sampler.Sample(&rng_);
  }
  template <class S, class = void>
  struct HasSampleNear : std::false_type {};
  template <class S>
  struct HasSampleNear<S, std::void_t<decltype(std::declval<const S&>().SampleNear(
                              Pose{}, int32_t{}, int64_t{}, static_cast<Rng*>(nullptr)))>>
      : std::true_type {};
  // The prior of a search after a loss: the mean of the (resampled) lost
  // cloud, moved on by every Predict() as one more particle.
  void StartLostPrior();
  void RestartAverages() { averages_valid_ = false; }
  // Systematic draw of m particles from ps_ (cumulative weights cum_) into out.
  void Systematic(uint32_t m, ParticleSet* out);
  uint32_t CountBins(const ParticleSet& s, size_t from);

  FilterParams p_;
  Rng rng_;
  ParticleSet ps_;
  ParticleSet scratch_;
  std::vector<q16_16_t> ll_;
  std::vector<q16_16_t> tll_;  // Temper()'s output
  // Temper()'s places: open addressing with generation stamps, as the KLD bins.
  std::vector<uint64_t> place_keys_;
  std::vector<uint32_t> place_gen_;
  std::vector<q16_16_t> place_best_;
  std::vector<uint64_t> place_before_, place_after_;  // sums of 2^lw, Q0.32
  std::vector<uint32_t> place_of_;
  uint32_t place_gen_id_ = 0;
  std::vector<uint32_t> w_;    // 2^log_w, Q0.32
  std::vector<uint64_t> cum_;  // running sums of w_
  bool weights_fresh_ = false;
  uint32_t ess_ = 0;
  uint32_t last_injected_ = 0;
  bool averages_valid_ = false;
  bool global_phase_ = false;     // uniform start, not yet gathered
  bool lost_prior_ = false;       // searching after a loss, prior_ valid
  uint32_t prior_left_ = 0;       // updates the prior still holds (lost_prior_updates)
  ParticleSet prior_;             // one pose: the lost cloud's mean
  bool scan_informative_ = true;  // SetScanInformative()
  uint32_t hold_ = 0;             // updates left at n_max after an injection
  SearchStage stage_ = SearchStage::kTracking;
  RecoveryCounts recovery_;
  uint32_t t_ms_ = 0;               // SetMotion: robot time of this update
  uint32_t pending_travel_um_ = 0;  // SetMotion: motion since the last update
  int64_t pending_turn_urad_ = 0;
  uint32_t local_since_ms_ = 0;  // when the local search began
  uint64_t verified_um_ = 0;     // travel in the band since the local search's last miss
  // Travel while tracking since the last slide recovered (a later loss
  // within local_search_travel_um continues that search).
  uint64_t tracked_um_ = UINT64_MAX / 2;
  uint64_t local_travel_um_ = 0;  // travel and turn of the local search so far
  int64_t local_turn_urad_ = 0;
  uint32_t search_travel_um_ = 0;  // travel since the global search began
  q16_16_t w_slow_ = 0, w_fast_ = 0;
  q16_16_t log2_alpha_slow_, log2_keep_slow_, log2_alpha_fast_, log2_keep_fast_;
  // KLD bin set: open addressing with generation stamps (no clearing).
  std::vector<uint64_t> bin_keys_;
  std::vector<uint32_t> bin_gen_;
  uint32_t gen_ = 0;
  int64_t inv_bin_q32_;
};

}  // namespace khep::localisation
