// host/localisation integer math against a floating-point reference: log2,
// exp2, log-sum-exp, angle conversions, the PRNG and its normal deviates.
#include <algorithm>
#include <cmath>
#include <vector>

#include "khep/localisation/fx_math.hpp"
#include "khep/localisation/particles.hpp"
#include "khep/localisation/rng.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
namespace fx = khep::localisation::fx;

constexpr double kPi = 3.14159265358979323846;

void test_log2_within_one_lsb(void** state) {
  (void)state;
  assert_int_equal(fx::Log2(0), fx::kLog2Zero);
  assert_int_equal(fx::Log2(1), 0);
  assert_int_equal(fx::Log2(2), 65536);
  assert_int_equal(fx::Log2(uint64_t{1} << 40), 40 << 16);
  double worst = 0;
  uint64_t x = 3;
  for (int i = 0; i < 20000; i++) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    const uint64_t v = (x >> (i % 60)) | 1;
    const double want = std::log2(static_cast<double>(v)) * 65536;
    worst = std::max(worst, std::fabs(fx::Log2(v) - want));
  }
  print_message("log2: worst error %.3f LSB\n", worst);
  assert_true(worst <= 1.0);
}

void test_exp2_and_logsumexp(void** state) {
  (void)state;
  assert_int_equal(fx::Exp2Neg(0), 0xFFFFFFFFu);
  assert_int_equal(fx::Exp2Neg(-65536), 0x80000000u);
  assert_int_equal(fx::Exp2Neg(-(33 << 16)), 0);
  double worst_rel = 0;
  for (int32_t e = -1; e > -(31 << 16); e -= 977) {
    const double want = std::exp2(e / 65536.0) * 4294967296.0;
    const double got = fx::Exp2Neg(e);
    worst_rel = std::max(worst_rel, std::fabs(got - want) / want - 1.0 / want);
  }
  print_message("exp2: worst relative error %.2e (beyond 1 LSB)\n", worst_rel);
  assert_true(worst_rel < 1e-7);  // linear interpolation: (ln 2 / 1024)^2 / 8 = 5.7e-8
  // log2(2^a + 2^b)
  double worst = 0;
  for (int32_t a = -(20 << 16); a <= 0; a += 40000) {
    for (int32_t b = -(20 << 16); b <= 0; b += 53000) {
      const double want = std::log2(std::exp2(a / 65536.0) + std::exp2(b / 65536.0)) * 65536;
      worst = std::max(worst, std::fabs(fx::Log2Add(a, b) - want));
    }
  }
  print_message("log2add: worst error %.3f LSB\n", worst);
  assert_true(worst <= 2.0);
  assert_int_equal(fx::Log2Add(-(3 << 16), fx::kLog2Zero), -(3 << 16));
  assert_int_equal(fx::Log2Add(-(3 << 16), -(3 << 16)), -(2 << 16));
}

void test_angle_conversions(void** state) {
  (void)state;
  assert_int_equal(loc::Angle32FromMdeg(90000), 0x40000000u);
  assert_int_equal(loc::Angle32FromMdeg(-90000), 0xC0000000u);
  assert_int_equal(loc::Angle32FromMdeg(450000), 0x40000000u);
  // pi/2 rad = 1570796.3 urad -> 2^30.
  assert_true(std::abs(static_cast<int64_t>(loc::Angle32FromUrad(1570796)) - (1 << 30)) <= 300);
  for (int64_t u : {-3141592LL, -1000000LL, -1LL, 0LL, 7LL, 123456LL, 3141592LL}) {
    const int32_t a = loc::Angle32FromUrad(u);
    const double want = u / (2 * kPi * 1e6) * 4294967296.0;
    assert_true(std::fabs(static_cast<double>(a) - want) <= 1.0);
    assert_true(std::llabs(loc::UradFromAngle32(a) - u) <= 1);
  }
}

void test_rng_streams(void** state) {
  (void)state;
  loc::Rng a(1), b(1), c(2);
  bool differ = false;
  for (int i = 0; i < 100; i++) {
    const uint32_t x = a.Next();
    assert_int_equal(x, b.Next());
    differ = differ || x != c.Next();
  }
  assert_true(differ);
  // Below(n) is uniform: chi-square over 10 cells.
  loc::Rng r(7);
  int counts[10] = {0};
  const int n = 100000;
  for (int i = 0; i < n; i++) counts[r.Below(10)]++;
  double chi2 = 0;
  for (int c10 : counts) chi2 += (c10 - n / 10.0) * (c10 - n / 10.0) / (n / 10.0);
  assert_true(chi2 < 27.9);  // 99.9 % point for 9 degrees of freedom
  for (int i = 0; i < 1000; i++) assert_true(r.Below64(12345678901ull) < 12345678901ull);
}

double NormalQuantile(double u) {
  // Bisection on the complementary error function; a reference only.
  double lo = -10, hi = 10;
  for (int i = 0; i < 200; i++) {
    const double mid = 0.5 * (lo + hi);
    if (0.5 * std::erfc(-mid / std::sqrt(2.0)) < u)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

void test_normal_table_and_samples(void** state) {
  (void)state;
  const q16_16_t* t = loc::NormalTable();
  // The table is the exact quantile times one common scale (unit variance
  // after the tails are cut): fit it in the middle, check everywhere.
  const int k = loc::kNormalTableSize;
  const int mid = k / 2 + k / 4;
  const double scale = t[mid] / 65536.0 / NormalQuantile((mid + 0.5) / k);
  assert_true(scale > 1.0 && scale < 1.01);
  double worst = 0;
  for (int i = 0; i < k; i++) {
    const double want = NormalQuantile((i + 0.5) / k) * scale;
    worst = std::max(worst, std::fabs(t[i] / 65536.0 - want));
    assert_int_equal(t[i], -t[k - 1 - i]);
  }
  print_message("normal table: scale %.5f, worst error %.2e\n", scale, worst);
  assert_true(worst < 1e-3);
  // Sample moments and a few probabilities.
  loc::Rng r(11);
  const int n = 400000;
  double s1 = 0, s2 = 0, s4 = 0;
  int within1 = 0, within2 = 0;
  for (int i = 0; i < n; i++) {
    const double z = r.Normal() / 65536.0;
    s1 += z;
    s2 += z * z;
    s4 += z * z * z * z;
    within1 += std::fabs(z) < 1;
    within2 += std::fabs(z) < 2;
  }
  const double mean = s1 / n, var = s2 / n - mean * mean;
  print_message("normal samples: mean %.4f var %.4f kurtosis %.3f P(|z|<1) %.4f P(|z|<2) %.4f\n",
                mean, var, s4 / n / (var * var), within1 / double(n), within2 / double(n));
  assert_true(std::fabs(mean) < 0.005);
  assert_true(std::fabs(var - 1) < 0.01);
  assert_true(std::fabs(within1 / double(n) - 0.6827) < 0.004);
  assert_true(std::fabs(within2 / double(n) - 0.9545) < 0.003);
  assert_true(std::fabs(s4 / n / (var * var) - 3) < 0.15);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_log2_within_one_lsb),      cmocka_unit_test(test_exp2_and_logsumexp),
      cmocka_unit_test(test_angle_conversions),        cmocka_unit_test(test_rng_streams),
      cmocka_unit_test(test_normal_table_and_samples),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
