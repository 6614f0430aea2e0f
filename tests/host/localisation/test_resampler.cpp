// host/localisation resampling: the low-variance resampler's counts (each
// particle copied floor or ceil of N w_i times, unbiased over seeds), the
// effective sample size, selective resampling, KLD-sampling's particle count,
// augmented-MCL injection, the estimate, and determinism.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "khep/localisation/kld.hpp"
#include "khep/localisation/particle_filter.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;

// Particle i at x = i mm, y = 0, heading 0, with a log2-weight drawn from
// [-3, 0] bits by a fixed generator (not periodic, so no draw pattern repeats).
std::vector<loc::Pose> Line(int n) {
  std::vector<loc::Pose> v(static_cast<size_t>(n));
  for (int i = 0; i < n; i++) v[static_cast<size_t>(i)] = {i * 1000, 0, 0};
  return v;
}
q16_16_t LogW(int i) {
  uint32_t h = static_cast<uint32_t>(i) * 2654435761u;
  h ^= h >> 15;
  return -static_cast<q16_16_t>(h % (3u << 16));
}
double W(int i) { return std::exp2(LogW(i) / 65536.0); }

loc::FilterParams Fixed(uint64_t seed) {
  loc::FilterParams p;
  p.seed = seed;
  p.kld = false;
  p.alpha_fast = 0;
  p.n_min = 1;
  p.n_max = 10000;
  return p;
}

std::vector<int> Copies(const loc::ParticleFilter& f, int n) {
  std::vector<int> c(static_cast<size_t>(n), 0);
  for (size_t i = 0; i < f.particles().size(); i++)
    c[static_cast<size_t>(f.particles().x_um[i] / 1000)]++;
  return c;
}

void Weigh(loc::ParticleFilter* f, int n) {
  std::vector<q16_16_t> ll(static_cast<size_t>(n));
  for (int i = 0; i < n; i++) ll[static_cast<size_t>(i)] = LogW(i);
  f->AddLogLikelihood(ll.data(), 0);
}

void test_low_variance_counts(void** state) {
  (void)state;
  const int n = 1000;
  // The filter renormalises so the best particle holds weight 1.
  double top = 0;
  for (int i = 0; i < n; i++) top = std::max(top, W(i));
  double sum_w = 0;
  for (int i = 0; i < n; i++) sum_w += W(i) / top;
  std::vector<double> mean(static_cast<size_t>(n), 0);
  const int seeds = 2000;
  for (int s = 1; s <= seeds; s++) {
    loc::ParticleFilter f(Fixed(static_cast<uint64_t>(s)));
    f.SetParticles(Line(n));
    Weigh(&f, n);
    const loc::ResampleStats st = f.ResampleNoInjection(true);
    assert_true(st.resampled);
    assert_int_equal(f.particles().size(), n);
    const std::vector<int> c = Copies(f, n);
    for (int i = 0; i < n; i++) {
      // Systematic resampling: every count is floor or ceil of N w_i / sum w
      // (the weights' 1e-7 relative error can tip an exact integer).
      const double e = n * W(i) / top / sum_w;
      const int ci = c[static_cast<size_t>(i)];
      assert_true(ci >= static_cast<int>(std::floor(e - 1e-4)) &&
                  ci <= static_cast<int>(std::ceil(e + 1e-4)));
      mean[static_cast<size_t>(i)] += ci / static_cast<double>(seeds);
    }
    if (s == 1)
      for (size_t i = 0; i < f.particles().size(); i++) assert_int_equal(f.particles().log_w[i], 0);
  }
  // Unbiased: each particle's mean count over the seeds is N w_i / sum w;
  // a count is a Bernoulli of floor/ceil, so its standard error is below
  // 0.5 / sqrt(2000) = 0.011.
  double worst = 0;
  for (int i = 0; i < n; i++)
    worst = std::max(worst, std::fabs(mean[static_cast<size_t>(i)] - n * W(i) / top / sum_w));
  print_message("worst |mean copies - N w / sum w| over %d particles: %.4f\n", n, worst);
  assert_true(worst < 0.05);
}

void test_effective_sample_size(void** state) {
  (void)state;
  const int n = 1000;
  loc::ParticleFilter f(Fixed(1));
  f.SetParticles(Line(n));
  std::vector<q16_16_t> ll(n, -(5 << 16));
  f.AddLogLikelihood(ll.data(), 0);
  assert_int_equal(f.Ess(), n);  // equal weights
  // One particle 5 bits ahead of the rest: (1 + 999 / 32)^2 / (1 + 999 / 1024).
  ll[7] = 0;
  f.AddLogLikelihood(ll.data(), 0);
  assert_true(std::abs(static_cast<int>(f.Ess()) - 525) <= 1);
  // 100 bits ahead (the rest sit at the 60-bit floor): N_eff = 1.
  std::fill(ll.begin(), ll.end(), -(100 << 16));
  ll[7] = 0;
  f.AddLogLikelihood(ll.data(), 0);
  assert_int_equal(f.Ess(), 1);
  // Half at weight 1, half at 1/2: (N/2 * 1.5)^2 / (N/2 * 1.25) = 0.9 N.
  loc::ParticleFilter g(Fixed(1));
  g.SetParticles(Line(n));
  for (int i = 0; i < n; i++) ll[static_cast<size_t>(i)] = i % 2 ? -65536 : 0;
  g.AddLogLikelihood(ll.data(), 0);
  assert_true(std::abs(static_cast<int>(g.Ess()) - 900) <= 2);
  // Selective: N_eff = 0.9 N >= N / 2 -> no resampling; after a sharp
  // update N_eff < N / 2 -> resampling.
  assert_false(g.ResampleNoInjection().resampled);
  for (int i = 0; i < n; i++) ll[static_cast<size_t>(i)] = i % 10 ? -(10 << 16) : 0;
  g.AddLogLikelihood(ll.data(), 0);
  assert_true(g.Ess() < n / 2);
  assert_true(g.ResampleNoInjection().resampled);
}

void test_kld_bound_values(void** state) {
  (void)state;
  const q16_16_t eps = 3277, z = 152452;  // 0.05, 2.3263
  assert_int_equal(loc::KldSampleCount(0, eps, z), 0);
  assert_int_equal(loc::KldSampleCount(1, eps, z), 0);
  uint32_t prev = 0;
  for (uint32_t k = 2; k <= 20000; k += (k < 100 ? 1 : 97)) {
    const double km1 = k - 1.0, e = eps / 65536.0, zz = z / 65536.0;
    const double b = 2 / (9 * km1);
    const double want = km1 / (2 * e) * std::pow(1 - b + std::sqrt(b) * zz, 3);
    const uint32_t got = loc::KldSampleCount(k, eps, z);
    assert_true(std::fabs(got - std::ceil(want)) <= 1 + 2e-4 * want);
    assert_true(got >= prev);
    prev = got;
  }
  // Hand values: k = 2 -> 10 (1 - 0.2222 + 0.4714 * 2.3263)^3 = 65.8 -> 66;
  // k = 100 -> 990 (1 - 0.002245 + 0.047378 * 2.3263)^3 = 1346.4 -> 1347.
  assert_int_equal(loc::KldSampleCount(2, eps, z), 66);
  assert_true(std::abs(static_cast<int>(loc::KldSampleCount(100, eps, z)) - 1347) <= 1);
}

void test_kld_adapts_the_count(void** state) {
  (void)state;
  loc::FilterParams p;
  p.alpha_fast = 0;
  p.n_min = 50;
  p.n_max = 4000;
  // All particles inside one 20 mm bin: the count falls to n_min.
  loc::ParticleFilter f(p);
  std::vector<loc::Pose> tight(1000, loc::Pose{5000, 5000, 100});
  f.SetParticles(tight);
  const loc::ResampleStats a = f.ResampleNoInjection(true);
  assert_int_equal(a.bins, 1);
  assert_int_equal(f.particles().size(), 50);
  // Spread over 30 x 30 bins of 20 mm and 36 headings: the count rises to
  // clamp(n(k)) with k the bins of the first draw.
  loc::ParticleFilter g(p);
  std::vector<loc::Pose> wide;
  loc::Rng r(4);
  for (int i = 0; i < 1000; i++)
    wide.push_back(
        {static_cast<int32_t>(r.Below(600000)), static_cast<int32_t>(r.Below(600000)), r.Next()});
  g.SetParticles(wide);
  const loc::ResampleStats b = g.ResampleNoInjection(true);
  const uint32_t want =
      std::min<uint32_t>(4000, loc::KldSampleCount(b.bins, p.kld_epsilon, p.kld_z));
  print_message("wide cloud: %u bins -> %zu particles (bound %u)\n", b.bins, g.particles().size(),
                loc::KldSampleCount(b.bins, p.kld_epsilon, p.kld_z));
  assert_true(b.bins > 900);
  assert_int_equal(g.particles().size(), want);
}

// A sampler that puts every injected particle at one recognisable pose.
struct MarkerSampler {
  loc::Pose Sample(loc::Rng* rng) const {
    (void)rng;
    return {-777000, -777000, 0};
  }
};

// A long run of good agreement: 200 updates of `good` readings, each
// followed by a resampling with `sampler`.
template <class Sampler>
void Track(loc::ParticleFilter* f, const std::vector<q16_16_t>& good, const Sampler& sampler) {
  for (int k = 0; k < 200; k++) {
    f->AddLogLikelihood(good.data(), 0);
    f->Resample(sampler);
  }
}

// `bad` readings until the filter counts as lost and searches (at most 50
// updates); returns how many it took, the last resampling in *last.
template <class Sampler>
int UntilLost(loc::ParticleFilter* f, const std::vector<q16_16_t>& bad, const Sampler& sampler,
              loc::ResampleStats* last) {
  int k = 0;
  while (!f->global_phase() && k < 50) {
    f->AddLogLikelihood(bad.data(), 0);
    *last = f->Resample(sampler);
    k++;
  }
  return k;
}

void test_augmented_mcl_injects_when_lost(void** state) {
  (void)state;
  loc::FilterParams p = Fixed(1);
  p.alpha_slow = 66;
  p.alpha_fast = 6554;
  p.injection_margin_log2 = 0;  // Thrun's rule as printed; the band is tested below
  p.injection_max = 16384;      // 0.25
  p.lost_log2 = 0;              // augmented MCL alone (the search is tested below)
  loc::ParticleFilter f(p);
  f.SetParticles(Line(500));
  std::vector<q16_16_t> good(500, -(1 << 16)), bad(500, -(9 << 16));
  // A long run of good agreement, then readings nothing explains.
  for (int k = 0; k < 200; k++) {
    f.AddLogLikelihood(good.data(), 0);
    assert_int_equal(f.InjectionProbabilityQ32(), 0);
    f.Resample(MarkerSampler());
  }
  int injected = 0;
  for (int k = 0; k < 5; k++) {
    f.AddLogLikelihood(bad.data(), 0);
    const uint32_t p_inject = f.InjectionProbabilityQ32();
    assert_true(p_inject > 0 && p_inject <= (16384u << 16));  // capped at 0.25
    injected += static_cast<int>(f.Resample(MarkerSampler()).injected);
  }
  // w_fast falls by log2(0.9 + 0.1 / 256) ~ 0.15 bit an update: injection
  // probabilities about 0.10, 0.19, then the 0.25 cap: ~520 of 500 per update.
  print_message("injected %d particles over 5 bad updates\n", injected);
  assert_true(injected > 350 && injected < 700);
  int markers = 0;
  for (size_t i = 0; i < f.particles().size(); i++) markers += f.particles().x_um[i] == -777000;
  assert_true(markers > 0);
  // Good readings again: w_fast climbs back to w_slow and injection stops.
  int k = 0;
  while (f.InjectionProbabilityQ32() > 0 && k < 200) {
    f.AddLogLikelihood(good.data(), 0);
    f.Resample(MarkerSampler());
    k++;
  }
  print_message("injection stopped after %d good updates\n", k);
  assert_true(k < 200);
}

void test_injection_dead_band(void** state) {
  (void)state;
  loc::FilterParams p = Fixed(1);  // default margin (1.5 bits) and cap (0.1)
  p.alpha_slow = 66;
  p.alpha_fast = 6554;
  loc::ParticleFilter f(p);
  f.SetParticles(Line(500));
  std::vector<q16_16_t> good(500, -(1 << 16)), mild(500, -(2 << 16)), bad(500, -(9 << 16));
  Track(&f, good, MarkerSampler());
  // A long stretch one bit worse: w_fast settles 1 bit below w_slow, inside
  // the band, so nothing is injected.
  for (int k = 0; k < 100; k++) {
    f.AddLogLikelihood(mild.data(), 0);
    assert_int_equal(f.InjectionProbabilityQ32(), 0);
    assert_int_equal(f.Resample(MarkerSampler()).injected, 0);
  }
  // Eight bits worse: w_fast leaves the band within a few updates, and the
  // probability is 1 - 2^(w_fast - w_slow + 1.5), capped at 0.1.
  int k = 0;
  while (f.InjectionProbabilityQ32() == 0 && k < 50) {
    f.AddLogLikelihood(bad.data(), 0);
    k++;
  }
  print_message("injection starts after %d bad updates\n", k);
  assert_true(k > 1 && k < 50);
  const double gap = (f.w_slow_log2() - f.w_fast_log2()) / 65536.0;
  const double want = std::min(0.1, 1 - std::exp2(-(gap - 1.5)));
  assert_true(std::fabs(f.InjectionProbabilityQ32() / 4294967296.0 - want) < 1e-3);
}

void test_lost_filter_searches_again(void** state) {
  (void)state;
  loc::FilterParams p = Fixed(1);  // default band, lost threshold and cap
  p.alpha_slow = 66;
  p.alpha_fast = 6554;
  p.local_search_travel_um = 0;  // straight to the global search (test_lost_stages: the local one)
  loc::ParticleFilter f(p);
  f.SetParticles(Line(500));
  std::vector<q16_16_t> good(500, -(1 << 16)), bad(500, -(12 << 16));
  Track(&f, good, MarkerSampler());
  assert_false(f.global_phase());
  // Readings nothing explains: first the capped trickle of augmented MCL,
  // then, once w_fast is 2 bits below w_slow, half the cloud is replaced
  // and the filter searches as after a global start.
  loc::ResampleStats st;
  const int k = UntilLost(&f, bad, MarkerSampler(), &st);
  print_message("lost after %d bad updates, %u of %u replaced\n", k, st.injected, st.after);
  assert_true(f.global_phase());
  assert_true(k > 2 && k < 50);
  assert_true(st.injected > 200 && st.injected < 300);  // half of 500
  assert_false(f.averages_valid());
}

// A sampler that also draws near a pose: there it marks y = -555 mm (the
// centre's x kept), anywhere else (-777, -777) mm.
struct NearMarkerSampler {
  loc::Pose Sample(loc::Rng* rng) const {
    (void)rng;
    return {-777000, -777000, 0};
  }
  loc::Pose SampleNear(const loc::Pose& c, int32_t sd_xy_um, int64_t sd_theta_urad,
                       loc::Rng* rng) const {
    (void)sd_xy_um;
    (void)sd_theta_urad;
    (void)rng;
    return {c.x_um, -555000, c.theta};
  }
};

// FilterParams::lost_prior_sd_um: the search after a loss draws half its
// poses near the lost cloud's mean ((250, 0) mm, the middle of the line of
// particles), and each starts at -min(3 bits, d^2 / 2 sd^2) for its distance
// d from it; after lost_prior_updates the search draws anywhere at no
// handicap.
void test_lost_search_prefers_the_near_place(void** state) {
  (void)state;
  loc::FilterParams p = Fixed(1);
  p.alpha_slow = 66;
  p.alpha_fast = 6554;
  p.lost_prior_cap_log2 = 3 << 16;  // on (off by default)
  p.lost_prior_sd_um = 600000;      // so that the near marker (555 mm) is inside the cap
  p.local_search_travel_um = 0;     // straight to the global search
  loc::ParticleFilter f(p);
  f.SetParticles(Line(500));
  std::vector<q16_16_t> good(500, -(1 << 16)), bad(500, -(12 << 16));
  Track(&f, good, NearMarkerSampler());
  loc::ResampleStats st;
  UntilLost(&f, bad, NearMarkerSampler(), &st);
  assert_true(f.global_phase());
  int near = 0, far = 0;
  q16_16_t near_w = 0, far_w = 0;
  const loc::ParticleSet& ps = f.particles();
  for (size_t i = 0; i < ps.size(); i++) {
    if (ps.y_um[i] == -555000) {
      near++;
      near_w = ps.log_w[i];
    } else if (ps.x_um[i] == -777000) {
      far++;
      far_w = ps.log_w[i];
    }
  }
  // Near: d = 555 mm at sd 600 mm, 0.428 nats = 0.617 bits. Far: 1.29 m,
  // 3.3 bits, so the 3-bit cap.
  print_message("lost: %d near (log-w %.3f bits), %d far (%.3f bits) of %zu\n", near,
                near_w / 65536.0, far, far_w / 65536.0, ps.size());
  assert_true(near > 80 && near < 170);
  assert_true(far > 80 && far < 170);
  assert_true(std::fabs(near_w / 65536.0 + 0.617) < 0.01);
  assert_int_equal(far_w, -(3 << 16));
  // The search goes on (bad readings): once the prior has lapsed, new poses
  // come from anywhere at weight 0.
  for (uint32_t u = 0; u < p.lost_prior_updates; u++) {
    f.AddLogLikelihood(bad.data(), 0);
    f.Resample(NearMarkerSampler(), true);
  }
  f.AddLogLikelihood(bad.data(), 0);
  st = f.Resample(NearMarkerSampler(), true);
  int fresh_near = 0, fresh_far_at_zero = 0;
  for (size_t i = 0; i < ps.size(); i++) {
    fresh_near += ps.y_um[i] == -555000 && ps.log_w[i] != 0;
    fresh_far_at_zero += ps.x_um[i] == -777000 && ps.log_w[i] == 0;
  }
  print_message("after the prior: %u injected, %d far at weight 0\n", st.injected,
                fresh_far_at_zero);
  assert_true(st.injected > 0);
  assert_int_equal(fresh_near, 0);
  assert_true(fresh_far_at_zero > 0);
}

// A scan the caller marks as not telling places apart (no sensor sees
// anything): the same bad readings that make the filter inject and then
// search (test_lost_filter_searches_again) change neither the averages nor
// the cloud's members; marked informative again, it injects as before.
void test_uninformative_scan_injects_nothing(void** state) {
  (void)state;
  loc::FilterParams p = Fixed(1);
  p.alpha_slow = 66;
  p.alpha_fast = 6554;
  loc::ParticleFilter f(p);
  f.SetParticles(Line(500));
  std::vector<q16_16_t> good(500, -(1 << 16)), bad(500, -(12 << 16));
  Track(&f, good, MarkerSampler());
  assert_true(f.scan_informative());
  const q16_16_t slow = f.w_slow_log2(), fast = f.w_fast_log2();
  f.SetScanInformative(false);
  for (int k = 0; k < 50; k++) {
    f.AddLogLikelihood(bad.data(), 0);
    const loc::ResampleStats st = f.Resample(MarkerSampler(), k % 10 == 0);
    assert_int_equal(st.injected, 0);
  }
  assert_int_equal(f.w_slow_log2(), slow);
  assert_int_equal(f.w_fast_log2(), fast);
  assert_false(f.global_phase());
  for (size_t i = 0; i < f.particles().size(); i++) assert_true(f.particles().x_um[i] != -777000);
  f.SetScanInformative(true);
  int injected = 0;
  for (int k = 0; k < 20; k++) {
    f.AddLogLikelihood(bad.data(), 0);
    injected += static_cast<int>(f.Resample(MarkerSampler()).injected);
  }
  assert_true(injected > 0);
}

void test_estimate_mean_and_covariance(void** state) {
  (void)state;
  loc::ParticleFilter f(Fixed(1));
  // Four particles at the corners of a 20 x 10 mm rectangle around
  // (100, 200) mm, headings +-10 deg around 90 deg.
  const uint32_t h = 0x40000000u, d10 = loc::Angle32FromMdeg(10000);
  f.SetParticles({{90000, 195000, h + d10},
                  {110000, 195000, h - d10},
                  {90000, 205000, h + d10},
                  {110000, 205000, h - d10}});
  const loc::Estimate e = f.ComputeEstimate(1234);
  assert_int_equal(e.t_ms, 1234);
  assert_int_equal(e.mean.x_um, 100000);
  assert_int_equal(e.mean.y_um, 200000);
  assert_true(std::abs(static_cast<int32_t>(e.mean.theta - h)) < 3000);     // 0.00025 deg
  assert_true(std::llabs(e.cov_xx_um2 - 100000000LL) < 100000000LL / 500);  // (10 mm)^2
  assert_true(std::llabs(e.cov_yy_um2 - 25000000LL) < 25000000LL / 500);    // (5 mm)^2
  assert_true(std::llabs(e.cov_xy_um2) < 100000);
  const double sd_t = std::sqrt(static_cast<double>(e.var_theta_urad2)) * 1e-6;
  assert_true(std::fabs(sd_t - 10 * 3.14159265358979 / 180) < 1e-4);
  assert_true(e.confident);  // sqrt(125) mm < 30 mm and 10 deg <= 10 deg
  // A wide cloud is not confident.
  f.SetParticles({{0, 0, 0}, {100000, 0, 0}});
  assert_false(f.ComputeEstimate(0).confident);
}

void test_same_seed_same_particles(void** state) {
  (void)state;
  auto run = [](uint64_t seed) {
    loc::FilterParams p;
    p.seed = seed;
    loc::ParticleFilter f(p);
    f.InitGaussian({100000, 100000, 0}, 20000, 174533, 800);
    std::vector<q16_16_t> ll;
    for (int k = 0; k < 30; k++) {
      ll.assign(f.particles().size(), 0);
      for (size_t i = 0; i < ll.size(); i++)
        ll[i] = -static_cast<q16_16_t>(std::abs(f.particles().x_um[i] - 100000 - 300 * k) / 4);
      f.AddLogLikelihood(ll.data(), 0);
      f.Resample(MarkerSampler());
    }
    return f.Hash();
  };
  assert_true(run(42) == run(42));
  assert_true(run(42) != run(43));
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_low_variance_counts),
      cmocka_unit_test(test_effective_sample_size),
      cmocka_unit_test(test_kld_bound_values),
      cmocka_unit_test(test_kld_adapts_the_count),
      cmocka_unit_test(test_augmented_mcl_injects_when_lost),
      cmocka_unit_test(test_injection_dead_band),
      cmocka_unit_test(test_lost_filter_searches_again),
      cmocka_unit_test(test_lost_search_prefers_the_near_place),
      cmocka_unit_test(test_uninformative_scan_injects_nothing),
      cmocka_unit_test(test_estimate_mean_and_covariance),
      cmocka_unit_test(test_same_seed_same_particles),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
