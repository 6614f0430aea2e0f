// host/localisation odometry motion model: the decomposition and its standard
// deviations against the book's formulas, and the sample statistics of many
// particles against the analytic ones. The alphas enter as variances, so a
// model that passed the variance as the standard deviation (the known AMCL
// bug) fails these tests by a wide margin.
#include <cmath>
#include <vector>

#include "khep/localisation/odom_motion_model.hpp"
#include "khep/localisation/particles.hpp"
#include "khep/localisation/rng.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
constexpr double kPi = 3.14159265358979323846;
constexpr double kA32ToRad = 2 * kPi / 4294967296.0;

loc::Pose P(double x_mm, double y_mm, double deg) {
  loc::Pose p;
  p.x_um = static_cast<int32_t>(std::lround(x_mm * 1000));
  p.y_um = static_cast<int32_t>(std::lround(y_mm * 1000));
  p.theta = loc::Angle32FromMdeg(std::llround(deg * 1000));
  return p;
}

q16_16_t Q(double a) { return static_cast<q16_16_t>(std::lround(a * 65536)); }

struct Stats {
  double mean_x, mean_y, mean_t, sd_x, sd_y, sd_t;  // mm, mm, rad
};

// Apply one motion to n particles all starting at `start`.
Stats Sample(const loc::OdomMotionParams& p, loc::Pose start, loc::Pose prev, loc::Pose cur,
             int n = 40000) {
  loc::ParticleSet ps;
  ps.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; i++) ps.set_pose(static_cast<size_t>(i), start);
  loc::Rng rng(5);
  loc::OdomMotionModel(p).Apply({prev, cur}, &ps, &rng);
  double sx = 0, sy = 0, st = 0, sxx = 0, syy = 0, stt = 0;
  for (int i = 0; i < n; i++) {
    const double x = ps.x_um[static_cast<size_t>(i)] / 1000.0;
    const double y = ps.y_um[static_cast<size_t>(i)] / 1000.0;
    const double t =
        static_cast<int32_t>(ps.theta[static_cast<size_t>(i)] - start.theta) * kA32ToRad;
    sx += x;
    sy += y;
    st += t;
    sxx += x * x;
    syy += y * y;
    stt += t * t;
  }
  Stats s;
  s.mean_x = sx / n;
  s.mean_y = sy / n;
  s.mean_t = st / n;
  s.sd_x = std::sqrt(sxx / n - s.mean_x * s.mean_x);
  s.sd_y = std::sqrt(syy / n - s.mean_y * s.mean_y);
  s.sd_t = std::sqrt(stt / n - s.mean_t * s.mean_t);
  return s;
}

bool Near(double got, double want, double rel) { return std::fabs(got - want) <= rel * want; }

void test_decomposition_and_deviations(void** state) {
  (void)state;
  loc::OdomMotionParams p;
  p.alpha1 = Q(0.3);
  p.alpha2 = Q(0.7);
  p.alpha3 = Q(0.05);
  p.alpha4 = Q(0.02);
  const loc::OdomMotionModel m(p);
  // From (10, 20) mm facing 30 deg to (13, 24) mm facing 40 deg.
  const auto d = m.Decompose({P(10, 20, 30), P(13, 24, 40)});
  const double trans = 0.005;  // m
  const double rot1 = std::atan2(4.0, 3.0) - 30 * kPi / 180;
  const double rot2 = 10 * kPi / 180 - rot1;
  assert_int_equal(d.trans_um, 5000);
  assert_true(std::fabs(d.rot1 * kA32ToRad - rot1) < 2e-4);
  assert_true(std::fabs(d.rot2 * kA32ToRad - rot2) < 2e-4);
  const double sd1 = std::sqrt(0.3 * rot1 * rot1 + 0.7 * trans * trans);
  const double sdt = std::sqrt(0.05 * trans * trans + 0.02 * (rot1 * rot1 + rot2 * rot2));
  const double sd2 = std::sqrt(0.3 * rot2 * rot2 + 0.7 * trans * trans);
  assert_true(Near(d.sd_rot1_a32_q8 / 256.0 * kA32ToRad, sd1, 1e-3));
  assert_true(Near(d.sd_trans_um_q8 / 256.0 * 1e-6, sdt, 1e-3));
  assert_true(Near(d.sd_rot2_a32_q8 / 256.0 * kA32ToRad, sd2, 1e-3));
  // No motion, no noise, no draws.
  const auto z = m.Decompose({P(10, 20, 30), P(10, 20, 30)});
  assert_int_equal(z.trans_um, 0);
  assert_int_equal(z.sd_rot1_a32_q8, 0);
  assert_int_equal(z.sd_trans_um_q8, 0);
}

void test_translation_noise_statistics(void** state) {
  (void)state;
  loc::OdomMotionParams p;
  p.alpha1 = p.alpha2 = p.alpha4 = 0;
  p.alpha3 = Q(0.2);
  // 10 mm straight ahead along +x from a particle facing +x.
  const Stats s = Sample(p, P(100, 50, 0), P(0, 0, 0), P(10, 0, 0));
  const double sd = std::sqrt(0.2) * 10;  // mm; the variance bug gives 0.2 * 10^2 = 20 mm
  print_message("trans: mean %.4f mm sd %.4f mm (analytic %.4f)\n", s.mean_x - 100, s.sd_x, sd);
  assert_true(std::fabs(s.mean_x - 110) < 0.05);
  assert_true(Near(s.sd_x, sd, 0.02));
  assert_true(s.sd_y < 1e-3);
  assert_true(s.sd_t < 1e-9);
}

void test_rotation_noise_statistics(void** state) {
  (void)state;
  loc::OdomMotionParams p;
  p.alpha2 = p.alpha3 = p.alpha4 = 0;
  p.alpha1 = Q(0.1);
  // Turn on the spot by 60 deg: rot1 = 0, rot2 = 60 deg.
  const Stats s = Sample(p, P(0, 0, 0), P(0, 0, 10), P(0, 0, 70));
  const double rot = 60 * kPi / 180;
  const double sd = std::sqrt(0.1) * rot;  // 0.331 rad; the variance bug: 0.110 rad
  print_message("rot: mean %.4f rad sd %.4f rad (analytic %.4f)\n", s.mean_t, s.sd_t, sd);
  assert_true(std::fabs(s.mean_t - rot) < 0.005);
  assert_true(Near(s.sd_t, sd, 0.02));
  assert_true(s.sd_x < 1e-3 && s.sd_y < 1e-3);
}

void test_rotation_from_translation_statistics(void** state) {
  (void)state;
  loc::OdomMotionParams p;
  p.alpha1 = p.alpha3 = p.alpha4 = 0;
  p.alpha2 = Q(0.5);
  // 20 mm ahead: rot1 and rot2 each get sd sqrt(0.5) * 0.02 m = 14.1 mrad,
  // so the heading spreads by sqrt(2) of that and y by trans * sd_rot1.
  const Stats s = Sample(p, P(0, 0, 0), P(0, 0, 0), P(20, 0, 0));
  const double sd_rot = std::sqrt(0.5) * 0.02;
  print_message("rot from trans: sd theta %.5f (analytic %.5f), sd y %.4f mm (analytic %.4f)\n",
                s.sd_t, std::sqrt(2.0) * sd_rot, s.sd_y, 20 * sd_rot);
  assert_true(Near(s.sd_t, std::sqrt(2.0) * sd_rot, 0.02));
  assert_true(Near(s.sd_y, 20 * sd_rot, 0.03));
  assert_true(std::fabs(s.mean_x - 20) < 0.01);
}

void test_reversing_is_not_a_half_turn(void** state) {
  (void)state;
  loc::OdomMotionParams p;
  p.alpha2 = p.alpha3 = p.alpha4 = 0;
  p.alpha1 = Q(0.2);
  // Backwards 10 mm: rot1 = 180 deg, whose noise magnitude is
  // min(|rot|, pi - |rot|) = 0, so the heading stays put.
  const Stats s = Sample(p, P(50, 50, 0), P(0, 0, 0), P(-10, 0, 0), 5000);
  assert_true(std::fabs(s.mean_x - 40) < 0.01);
  assert_true(s.sd_t < 1e-3);
  // The same motion read in a rotated odometry frame moves the particle the
  // same way relative to its own heading.
  const Stats r = Sample(p, P(50, 50, 90), P(0, 0, 0), P(-10, 0, 0), 5000);
  assert_true(std::fabs(r.mean_y - 40) < 0.01);
  assert_true(std::fabs(r.mean_x - 50) < 0.01);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_decomposition_and_deviations),
      cmocka_unit_test(test_translation_noise_statistics),
      cmocka_unit_test(test_rotation_noise_statistics),
      cmocka_unit_test(test_rotation_from_translation_statistics),
      cmocka_unit_test(test_reversing_is_not_a_half_turn),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
