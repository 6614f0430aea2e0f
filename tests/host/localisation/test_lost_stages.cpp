// host/localisation lost handling (ParticleFilter's search stages): a small
// slide is recovered by the local search without a global one, a kidnap
// goes global once the local search has travelled its stretch, and a
// two-fold symmetric world keeps both places (no confident estimate) until
// a reading tells them apart.
//
// The world is a toy one, so the filter's rules are what is tested: poses
// in a 1.6 x 0.8 m box, the likelihood of a particle -min(40, (d / 10 mm)^2)
// bits for its distance d from the nearest true place (heading ignored, so
// every pose drawn keeps heading 0), and the robot driving 2 mm per 40 ms
// update (SetMotion).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "khep/localisation/particle_filter.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;

constexpr int32_t kBoxXUm = 1600000, kBoxYUm = 800000;
constexpr uint32_t kStepMs = 40, kStepUm = 2000;

// Uniform over the box (Sample) or Gaussian around a pose (SampleNear), as
// BeamMap draws them, all at heading 0.
struct BoxSampler {
  loc::Pose Sample(loc::Rng* rng) const {
    return {static_cast<int32_t>(rng->Below(kBoxXUm)), static_cast<int32_t>(rng->Below(kBoxYUm)),
            0};
  }
  loc::Pose SampleNear(const loc::Pose& c, int32_t sd_xy_um, int64_t sd_theta_urad,
                       loc::Rng* rng) const {
    (void)sd_theta_urad;
    const int64_t x = c.x_um + ((static_cast<int64_t>(rng->Normal()) * sd_xy_um) >> 16);
    const int64_t y = c.y_um + ((static_cast<int64_t>(rng->Normal()) * sd_xy_um) >> 16);
    return {static_cast<int32_t>(std::clamp<int64_t>(x, 0, kBoxXUm - 1)),
            static_cast<int32_t>(std::clamp<int64_t>(y, 0, kBoxYUm - 1)), 0};
  }
};

// The motion model of a robot whose odometry is right on average: every
// particle moves by a normal draw of sd_um per axis (the spread a real
// motion model adds per update; without it a cloud could only ever narrow).
struct Jitter {
  using Input = int32_t;  // sd per axis, um
  void Apply(const Input& sd_um, loc::ParticleSet* ps, loc::Rng* rng) const {
    for (size_t i = 0; i < ps->size(); i++) {
      ps->x_um[i] += static_cast<int32_t>((static_cast<int64_t>(rng->Normal()) * sd_um) >> 16);
      ps->y_um[i] += static_cast<int32_t>((static_cast<int64_t>(rng->Normal()) * sd_um) >> 16);
    }
  }
};

struct World {
  std::vector<loc::Pose> places;  // where the readings fit (the truth, or alike places)
};

// One update: the motion, the toy readings, a resampling. Returns the estimate.
loc::Estimate Step(loc::ParticleFilter* f, const World& w, uint32_t* t_ms) {
  *t_ms += kStepMs;
  f->SetMotion(*t_ms, kStepUm, 0);
  f->Predict(Jitter(), 1000);
  const loc::ParticleSet& ps = f->particles();
  std::vector<q16_16_t> ll(ps.size());
  for (size_t i = 0; i < ps.size(); i++) {
    double best = 40;
    for (const loc::Pose& q : w.places) {
      const double d_mm = std::hypot(ps.x_um[i] - q.x_um, ps.y_um[i] - q.y_um) / 1000.0;
      best = std::min(best, d_mm * d_mm / 100.0);
    }
    ll[i] = -static_cast<q16_16_t>(best * 65536);
  }
  f->AddLogLikelihood(ll.data(), 0);
  f->Resample(BoxSampler());
  return f->ComputeEstimate(*t_ms);
}

double ErrorMm(const loc::Estimate& e, const loc::Pose& q) {
  return std::hypot(e.mean.x_um - q.x_um, e.mean.y_um - q.y_um) / 1000.0;
}

// Tracking at `start` with the default parameters, 200 good updates.
// injection_max: augmented MCL's trickle (1 = about none, so that only the
// stages can find a kidnapped robot: in this toy world a uniform draw fits
// as well as a scan-guided one would).
loc::ParticleFilter Tracking(const loc::Pose& start, uint32_t* t_ms,
                             q16_16_t injection_max = loc::FilterParams().injection_max,
                             loc::FilterParams p = loc::FilterParams()) {
  p.n_min = 300;
  p.injection_max = injection_max;
  loc::ParticleFilter f(p);
  f.InitGaussian(start, 5000, 0, 500);
  const World w{{start}};
  for (int k = 0; k < 200; k++) Step(&f, w, t_ms);
  assert_int_equal(static_cast<int>(f.stage()), static_cast<int>(loc::SearchStage::kTracking));
  assert_true(f.ComputeEstimate(*t_ms).confident);
  return f;
}

// Augmented MCL's poses are drawn near the cloud while tracking
// (tracking_injection_sd_xy_um): a slide within their reach is followed
// without the filter ever counting as lost.
void test_slide_is_followed_while_tracking(void** state) {
  (void)state;
  uint32_t t_ms = 0;
  const loc::Pose start{400000, 300000, 0};
  loc::ParticleFilter f = Tracking(start, &t_ms);
  const loc::Pose truth{460000, 300000, 0};
  const World w{{truth}};
  int k = 0;
  loc::Estimate e;
  for (; k < 400; k++) {
    e = Step(&f, w, &t_ms);
    assert_true(e.stage == loc::SearchStage::kTracking);
    if (ErrorMm(e, truth) < 10 && e.confident) break;
  }
  const loc::RecoveryCounts& r = f.recovery();
  print_message("slide of 60 mm, tracking: %d updates, error %.1f mm\n", k, ErrorMm(e, truth));
  assert_true(k < 400);
  assert_int_equal(r.local_searches, 0);
  assert_int_equal(r.global_searches, 0);
  // Drawn anywhere (AMCL's recovery), the same slide needs the stages.
  loc::FilterParams anywhere;
  anywhere.tracking_injection_sd_xy_um = 0;
  t_ms = 0;
  loc::ParticleFilter g = Tracking(start, &t_ms, anywhere.injection_max, anywhere);
  bool left_tracking = false;
  for (int j = 0; j < 400; j++) {
    left_tracking = left_tracking || Step(&g, w, &t_ms).stage != loc::SearchStage::kTracking;
  }
  assert_true(left_tracking);
}

// Without augmented MCL's trickle only the stages can follow the slide: a
// search near the estimate, which finds it.
void test_slide_is_recovered_locally(void** state) {
  (void)state;
  uint32_t t_ms = 0;
  const loc::Pose start{400000, 300000, 0};
  loc::ParticleFilter f = Tracking(start, &t_ms, 1);
  // The estimate slid: the readings now fit a pose 60 mm along x.
  const loc::Pose truth{460000, 300000, 0};
  const World w{{truth}};
  bool searched_locally = false;
  int k = 0;
  loc::Estimate e;
  for (; k < 400; k++) {
    e = Step(&f, w, &t_ms);
    searched_locally = searched_locally || e.stage == loc::SearchStage::kLocal;
    assert_true(e.stage != loc::SearchStage::kGlobal);
    if (searched_locally && e.stage == loc::SearchStage::kTracking && e.confident) break;
  }
  const loc::RecoveryCounts& r = f.recovery();
  print_message("slide of 60 mm: %d updates, error %.1f mm, local %u recovered %u global %u\n", k,
                ErrorMm(e, truth), r.local_searches, r.slides_recovered, r.global_searches);
  assert_true(searched_locally);
  assert_true(k < 400);
  assert_int_equal(r.local_searches, 1);
  assert_int_equal(r.slides_recovered, 1);
  assert_int_equal(r.global_searches, 0);
  assert_true(ErrorMm(e, truth) < 10);
}

void test_kidnap_goes_global(void** state) {
  (void)state;
  uint32_t t_ms = 0;
  const loc::Pose start{300000, 300000, 0};
  loc::ParticleFilter f = Tracking(start, &t_ms, 1);
  // Carried 1.1 m away: nothing near the estimate fits.
  const loc::Pose truth{1400000, 500000, 0};
  const World w{{truth}};
  uint32_t local_from_ms = 0, global_from_ms = 0;
  loc::Estimate e;
  int k = 0;
  for (; k < 1500; k++) {
    e = Step(&f, w, &t_ms);
    if (e.stage == loc::SearchStage::kLocal && local_from_ms == 0) local_from_ms = t_ms;
    if (e.stage == loc::SearchStage::kGlobal && global_from_ms == 0) global_from_ms = t_ms;
    if (global_from_ms > 0 && e.confident) break;
  }
  const loc::RecoveryCounts& r = f.recovery();
  // The local search lasts its stretch of travel (0.3 m at 2 mm an update).
  const double local_mm = (global_from_ms - local_from_ms) / kStepMs * kStepUm / 1000.0;
  print_message(
      "kidnap of 1.1 m: local search over %.0f mm, confident after %d updates, "
      "error %.1f mm, local %u recovered %u global %u\n",
      local_mm, k, ErrorMm(e, truth), r.local_searches, r.slides_recovered, r.global_searches);
  assert_true(local_from_ms > 0 && global_from_ms > local_from_ms);
  assert_true(local_mm >= 290 && local_mm <= 310);
  assert_int_equal(r.local_searches, 1);
  assert_int_equal(r.slides_recovered, 0);
  assert_int_equal(r.global_searches, 1);
  assert_true(e.confident);
  assert_true(ErrorMm(e, truth) < 40);
}

void test_symmetric_world_keeps_two_modes(void** state) {
  (void)state;
  loc::FilterParams p;
  p.n_min = 300;
  loc::ParticleFilter f(p);
  f.InitUniform(BoxSampler(), p.n_max);
  uint32_t t_ms = 0;
  // Two places the readings cannot tell apart (a rectangle turned by 180
  // deg looks like this to a position-only likelihood).
  const loc::Pose a{400000, 400000, 0}, b{1200000, 400000, 0};
  const World alike{{a, b}};
  loc::Estimate e;
  for (int k = 0; k < 300; k++) {  // 0.6 m of travel
    e = Step(&f, alike, &t_ms);
    assert_false(e.confident);
  }
  print_message("alike places after 300 updates: %u modes, heaviest %u permille, stage %s\n",
                e.modes, e.cluster_permille, loc::SearchStageName(e.stage));
  assert_int_equal(e.modes, 2);
  assert_true(e.cluster_permille < 800);
  assert_int_equal(static_cast<int>(e.stage), static_cast<int>(loc::SearchStage::kGlobal));
  // A reading that only `a` explains splits them.
  const World split{{a}};
  int k = 0;
  while (k < 300 && !e.confident) {
    e = Step(&f, split, &t_ms);
    k++;
  }
  print_message("split after %d updates: %u modes, error %.1f mm\n", k, e.modes, ErrorMm(e, a));
  assert_true(e.confident);
  assert_int_equal(e.modes, 1);
  assert_true(ErrorMm(e, a) < 20);
}

// A global search does not end (or turn confident) before the robot has
// travelled global_min_travel_um, however tight the cloud.
void test_global_search_needs_travel(void** state) {
  (void)state;
  loc::FilterParams p;
  p.n_min = 300;
  loc::ParticleFilter f(p);
  f.InitUniform(BoxSampler(), p.n_max);
  const World w{{{800000, 400000, 0}}};
  uint32_t t_ms = 0;
  const int before = static_cast<int>(p.global_min_travel_um / kStepUm) - 1;
  loc::Estimate e;
  for (int k = 0; k < before; k++) {
    e = Step(&f, w, &t_ms);
    assert_false(e.confident);
    assert_true(f.global_phase());
  }
  for (int k = 0; k < 100 && !e.confident; k++) e = Step(&f, w, &t_ms);
  assert_true(e.confident);
  assert_false(f.global_phase());
}

// Determinism of the stages: the same seed gives the same particles.
void test_stages_are_deterministic(void** state) {
  (void)state;
  auto run = [] {
    uint32_t t_ms = 0;
    loc::ParticleFilter f = Tracking({400000, 300000, 0}, &t_ms);
    const World w{{{460000, 300000, 0}}};
    for (int k = 0; k < 100; k++) Step(&f, w, &t_ms);
    return f.Hash();
  };
  assert_true(run() == run());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_slide_is_followed_while_tracking),
      cmocka_unit_test(test_slide_is_recovered_locally),
      cmocka_unit_test(test_kidnap_goes_global),
      cmocka_unit_test(test_symmetric_world_keeps_two_modes),
      cmocka_unit_test(test_global_search_needs_travel),
      cmocka_unit_test(test_stages_are_deterministic),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
