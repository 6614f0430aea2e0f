// khepd calibrate's fit (a known floor, gain and curve exponent recovered
// from readings made by that model, with noise), the calibration file
// (written, read back, refused with the file and field named) and the
// config file's ir_model section.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "khep/app/ir_calibrate.hpp"
#include "khep/app/ir_model_config.hpp"
#include "khep/app/khepd_config.hpp"
#include "khep/localisation/ir_calibration.hpp"
#include "khep/mapping/ir_response.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::app::ConfigError;
using khep::app::IrModelConfig;
using khep::app::IrRangeBins;
using khep::localisation::IrSensorCalibration;
using khep::mapping::IrResponse;

// Readings of a sensor with this floor, gain and exponent against the
// default curve, at walls 5..110 mm away and with none in view, 10 %
// relative and 5 counts of floor noise, as khep-sim makes them.
IrRangeBins Readings(double floor, double gain, double exponent, unsigned seed) {
  const IrResponse curve;
  const double far = curve.points().back().raw;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  IrRangeBins b;
  for (int k = 0; k < 3000; k++) {
    const int32_t d_um = 5000 + (k * 37 % 105) * 1000;
    const double s = k % 5 == 0 ? 0 : curve.RawAt(d_um) - far;
    const double m = s > 0 ? gain * 200 * std::pow(s / 200, exponent) : 0;
    const double raw =
        std::clamp(std::round(floor + m * (1 + 0.1 * n(rng)) + 5 * n(rng)), 0.0, 1023.0);
    if (raw < 1000) b.Add(s, raw);
  }
  return b;
}

void test_fit_recovers_floor_gain_and_exponent(void** state) {
  (void)state;
  const IrResponse curve;
  struct Case {
    double floor, gain, exponent;
  } cases[] = {{80, 1.0, 1.0}, {36, 0.6, 1.5}, {150, 1.3, 1.0}, {20, 0.8, 0.8}};
  unsigned seed = 1;
  for (const Case& c : cases) {
    const khep::app::IrSensorFit f =
        khep::app::FitIrSensor(Readings(c.floor, c.gain, c.exponent, seed++), curve, {});
    const double g = f.cal.gain_q16 / 65536.0, e = f.cal.exponent_q16 / 65536.0;
    print_message("floor %.0f gain %.2f exponent %.2f: fitted %d, %.3f, %.3f (misfit %.1f)\n",
                  c.floor, c.gain, c.exponent, f.cal.floor_raw, g, e, f.rms_misfit_raw);
    assert_true(f.floor_fitted && f.gain_fitted && f.exponent_fitted);
    assert_true(std::fabs(f.cal.floor_raw - c.floor) <= 2);
    assert_true(std::fabs(g / c.gain - 1) <= 0.05);
    assert_true(std::fabs(e - c.exponent) <= 0.05);
  }
}

void test_fit_without_a_wall_keeps_the_prior(void** state) {
  (void)state;
  IrRangeBins b;
  for (int k = 0; k < 100; k++) b.Add(0, 60 + k % 3);
  IrSensorCalibration prior;
  prior.gain_q16 = 70000;
  const khep::app::IrSensorFit f = khep::app::FitIrSensor(b, IrResponse(), prior);
  assert_true(f.floor_fitted);
  assert_int_equal(f.cal.floor_raw, 61);
  assert_false(f.gain_fitted);
  assert_int_equal(f.cal.gain_q16, 70000);
  assert_int_equal(f.cal.exponent_q16, 65536);
}

std::string TempFile(const std::string& text) {
  char name[] = "/tmp/khep-ircal-XXXXXX";
  const int fd = mkstemp(name);
  assert_true(fd >= 0);
  close(fd);
  std::ofstream(name) << text;
  return name;
}

std::string LoadError(const std::string& text) {
  const std::string p = TempFile(text);
  IrModelConfig m;
  std::string e;
  try {
    khep::app::LoadIrCalibrationFile(p, &m);
  } catch (const ConfigError& x) {
    e = x.what();
  }
  std::remove(p.c_str());
  return e.empty() ? e : e.substr(p.size());  // from ": field ..."
}

void test_calibration_file_round_trip(void** state) {
  (void)state;
  std::vector<IrSensorCalibration> s(8);
  for (int j = 0; j < 8; j++) {
    s[static_cast<size_t>(j)].floor_raw = 30 + j;
    s[static_cast<size_t>(j)].gain_q16 = 50000 + 1000 * j;
    s[static_cast<size_t>(j)].exponent_q16 = 90000;
  }
  const std::string text = khep::app::IrCalibrationYaml("# test\n", s, {}, "world: \"w.yaml\"\n");
  const std::string p = TempFile(text);
  IrModelConfig m;
  khep::app::LoadIrCalibrationFile(p, &m);
  std::remove(p.c_str());
  assert_int_equal(m.sensors.size(), 8);
  for (int j = 0; j < 8; j++) {
    assert_int_equal(m.sensors[static_cast<size_t>(j)].floor_raw, 30 + j);
    // 4 decimals in the file: within 4e-5 of the gain.
    assert_true(std::abs(m.sensors[static_cast<size_t>(j)].gain_q16 - (50000 + 1000 * j)) <= 4);
    assert_true(std::abs(m.sensors[static_cast<size_t>(j)].exponent_q16 - 90000) <= 4);
  }
  // The config's copy (stored in a log) carries the sensors inline.
  khep::app::Config c;
  khep::app::ResolveDefaults(&c);
  c.ir_model = m;
  khep::app::Config back;
  khep::app::LoadConfigText(c.ToYaml(), "stored", &back);
  assert_int_equal(back.ir_model.sensors.size(), 8);
  assert_int_equal(back.ir_model.sensors[7].floor_raw, 37);
}

void test_bad_calibration_files_name_the_field(void** state) {
  (void)state;
  const std::string eight =
      "sensors: [{floor_raw: 80, gain: 1, curve_exponent: 1}, {floor_raw: 80, gain: 1, "
      "curve_exponent: 1}, {floor_raw: 80, gain: 1, curve_exponent: 1}, {floor_raw: 80, gain: 1, "
      "curve_exponent: 1}, {floor_raw: 80, gain: 1, curve_exponent: 1}, {floor_raw: 80, gain: 1, "
      "curve_exponent: 1}, {floor_raw: 80, gain: 1, curve_exponent: 1}, {floor_raw: 80, gain: 9, "
      "curve_exponent: 1}]\n";
  std::string e = LoadError(eight);
  print_message("%s\n", e.c_str());
  assert_true(e.find("field 'format'") != std::string::npos);
  e = LoadError("format: khepd-ir-calibration 1\n" + eight);
  print_message("%s\n", e.c_str());
  assert_true(e.find("field 'sensors[7].gain': value 9 out of range [0.25, 4]") !=
              std::string::npos);
  e = LoadError("format: khepd-ir-calibration 1\nsensors: [{floor_raw: 80}]\n");
  assert_true(e.find("field 'sensors': expected 8 sensors (0..7), got 1") != std::string::npos);
  e = LoadError("format: khepd-ir-calibration 1\ncolour: red\n");
  assert_true(e.find("field '(top level).colour': unknown key") != std::string::npos);
  e = LoadError("format: [\n");
  assert_true(e.find("not valid YAML") != std::string::npos);
}

void test_config_ir_model_section(void** state) {
  (void)state;
  khep::app::Config c;
  khep::app::LoadConfigText(
      "ir_model: {cone_deg: 60, rays: 7, reading_noise_pct: 25, floor_noise_raw: 4,\n"
      "  curve_mm_raw: [[10, 1000], [20, 264], [80, 36]]}\n",
      "my.yaml", &c);
  assert_true(c.ir_model.cone_deg == 60);
  assert_int_equal(c.ir_model.rays, 7);
  assert_int_equal(c.ir_model.curve.size(), 3);
  khep::localisation::LocaliserConfig lc;
  khep::app::ApplyIrModelTo(c.ir_model, &lc);
  assert_int_equal(lc.beam_map.cone_half_mdeg, 30000);
  assert_int_equal(lc.beam_map.cone_rays, 7);
  assert_int_equal(lc.ir.raw_noise_pm, 250);
  assert_int_equal(lc.ir.floor_noise_raw, 4);
  // Defaults are the localiser's own.
  khep::localisation::LocaliserConfig d, e;
  khep::app::ApplyIrModelTo(IrModelConfig(), &e);
  assert_int_equal(e.beam_map.cone_half_mdeg, d.beam_map.cone_half_mdeg);
  assert_int_equal(e.beam_map.cone_rays, d.beam_map.cone_rays);
  assert_int_equal(e.ir.raw_noise_pm, d.ir.raw_noise_pm);
  assert_int_equal(e.ir.floor_noise_raw, d.ir.floor_noise_raw);
  std::string err;
  try {
    khep::app::LoadConfigText("ir_model: {curve_mm_raw: [[10, 100], [20, 300]]}\n", "my.yaml", &c);
  } catch (const ConfigError& x) {
    err = x.what();
  }
  assert_true(err.find("my.yaml: field 'ir_model.curve_mm_raw'") != std::string::npos);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fit_recovers_floor_gain_and_exponent),
      cmocka_unit_test(test_fit_without_a_wall_keeps_the_prior),
      cmocka_unit_test(test_calibration_file_round_trip),
      cmocka_unit_test(test_bad_calibration_files_name_the_field),
      cmocka_unit_test(test_config_ir_model_section),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
