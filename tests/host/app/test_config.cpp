// khepd configuration: files, world robot constants, errors that name the
// file and the field, the copy stored in a log, durations.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "khep/app/khepd_config.hpp"
#include "khep/robot.h"

#include "cmocka_cpp.hpp"

namespace {

using khep::app::Config;
using khep::app::ConfigError;

// The ConfigError message of loading text, or "" when it loads.
std::string ErrorOf(const std::string& text) {
  Config c;
  try {
    khep::app::LoadConfigText(text, "my.yaml", &c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool Has(const std::string& s, const char* what) {
  if (s.find(what) != std::string::npos) return true;
  std::printf("'%s' lacks '%s'\n", s.c_str(), what);
  return false;
}

void test_valid_config(void** state) {
  (void)state;
  Config c;
  khep::app::LoadConfigText(
      "robot: {wheel_base_mm: 52.5, mm_per_pulse: 0.0833}\n"
      "link: {baud: 38400, protocol: stock, heartbeat_ms: 150, telemetry_period_ms: 40}\n"
      "drive: {mode: idle, cruise: 30}\nstatus: {every_s: 2}\n",
      "my.yaml", &c);
  assert_int_equal(c.wheel_base_um, 52500);
  assert_int_equal(c.pulse_nm, 83300);
  assert_int_equal(c.baud, 38400);
  assert_int_equal(c.protocol, khep::link::Protocol::kStock);
  assert_int_equal(c.heartbeat_ms, 150);
  assert_int_equal(c.telemetry_period_ms, 40);
  assert_int_equal(c.drive_mode, khep::app::DriveMode::kIdle);
  assert_int_equal(c.cruise, 30);
  assert_int_equal(c.status_every_s, 2);
  // The copy stored in a log reads back to the same configuration.
  Config again;
  khep::app::LoadConfigText(c.ToYaml(), "log", &again);
  assert_string_equal(again.ToYaml().c_str(), c.ToYaml().c_str());
  // Empty file: defaults, robot constants from robot.h.
  Config d;
  khep::app::LoadConfigText("", "empty.yaml", &d);
  khep::app::ResolveDefaults(&d);
  assert_int_equal(d.wheel_base_um, KHEP_WHEEL_BASE_UM);
  assert_int_equal(d.pulse_nm, KHEP_PULSE_NM);
}

void test_navigation_section(void** state) {
  (void)state;
  Config c;
  assert_false(c.nav_mode_set);
  khep::app::LoadConfigText(
      "navigation: {mode: baseline-2016, start: known, world: \"/w/a b: c.yaml\", "
      "filter_seed: 7, map_resolution_mm: 10, baseline_map_period_s: 3}\n"
      "drive: {mode: mission}\nrobot: {ir_geometry: player}\n",
      "nav.yaml", &c);
  assert_int_equal(c.ir_geometry, khep::app::IrGeometry::kPlayer);
  khep::app::ResolveDefaults(&c);
  assert_int_equal(c.nav_mode, khep::app::NavMode::kBaseline2016);
  assert_true(c.nav_mode_set);
  assert_int_equal(c.drive_mode, khep::app::DriveMode::kMission);
  assert_true(c.drive_mode_set);
  assert_string_equal(c.world_path.c_str(), "/w/a b: c.yaml");
  assert_int_equal(c.filter_seed, 7);
  assert_int_equal(c.map_resolution_mm, 10);
  assert_int_equal(c.baseline_map_period_s, 3);
  // Stored in a log and read back: the same (a path with ': ' survives).
  Config again;
  khep::app::LoadConfigText(c.ToYaml(), "log", &again);
  assert_string_equal(again.ToYaml().c_str(), c.ToYaml().c_str());
  assert_string_equal(again.world_path.c_str(), "/w/a b: c.yaml");
  // Any byte but NUL survives too (tests/regression/issue_18_config_world_path_newline:
  // a raw line break inside the quotes read back as a space).
  Config odd;
  odd.world_path = std::string("/w/line\nbreak\ttab\x01\x7f\"q\\");
  khep::app::ResolveDefaults(&odd);
  Config odd_again;
  khep::app::LoadConfigText(odd.ToYaml(), "log", &odd_again);
  assert_true(odd_again.world_path == odd.world_path);
  for (const char* m : {"dead-reckoning", "map-only", "localise", "baseline-2016", "slam"}) {
    assert_string_equal(khep::app::NavModeName(*khep::app::ParseNavMode(m)), m);
  }
  assert_false(khep::app::ParseNavMode("fastslam").has_value());
  assert_false(khep::app::ParseStartKind("maybe").has_value());
  assert_int_equal(*khep::app::ParseStartKind("unknown"), khep::app::StartKind::kUnknown);
}

void test_planning_section(void** state) {
  (void)state;
  Config c;
  assert_false(c.coastal);
  khep::app::LoadConfigText(
      "planning: {coastal: true, coastal_budget_mm: 30, coastal_nest_budget_mm: 20}\n", "plan.yaml",
      &c);
  assert_true(c.coastal);
  assert_int_equal(c.coastal_budget_mm, 30);
  assert_int_equal(c.coastal_nest_budget_mm, 20);
  khep::app::ResolveDefaults(&c);
  Config again;
  khep::app::LoadConfigText(c.ToYaml(), "log", &again);
  assert_true(again.coastal);
  assert_int_equal(again.coastal_nest_budget_mm, 20);
  assert_true(Has(ErrorOf("planning: {coastal: maybe}\n"),
                  "my.yaml: field 'planning.coastal': expected true or false"));
  assert_true(Has(ErrorOf("planning: {coastal_budget_mm: 2}\n"),
                  "field 'planning.coastal_budget_mm': value 2 out of range"));
  assert_true(Has(ErrorOf("planning: {budget: 2}\n"), "field 'planning.budget': unknown key"));
}

// lamp_model: the found lamps as landmarks; stored and read back, errors
// naming the file and the field, with units.
void test_lamp_model_section(void** state) {
  (void)state;
  Config c;
  assert_false(c.lamp_model.enabled);  // off unless asked for
  khep::app::LoadConfigText(
      "lamp_model: {enabled: true, min_fixes: 3, sigma_raw: 20, back_pct: 5, weight: 0.5,\n"
      "  curve_mm_raw: [[50, 430], [300, 150], [1000, 30]], max_lamp_sd_mm: 40}\n",
      "lamps.yaml", &c);
  assert_true(c.lamp_model.enabled);
  assert_int_equal(c.lamp_model.min_fixes, 3);
  assert_int_equal(c.lamp_model.params.sigma_raw, 20);
  assert_int_equal(c.lamp_model.params.back_pm, 50);
  assert_int_equal(c.lamp_model.params.weight_pm, 500);
  assert_int_equal(c.lamp_model.params.curve.size(), 3);
  assert_int_equal(c.lamp_model.params.curve[1].distance_um, 300000);
  assert_int_equal(c.lamp_model.params.max_lamp_sd_um, 40000);
  khep::app::ResolveDefaults(&c);
  Config again;
  khep::app::LoadConfigText(c.ToYaml(), "log", &again);
  assert_true(again.lamp_model.enabled);
  assert_int_equal(again.lamp_model.min_fixes, 3);
  assert_int_equal(again.lamp_model.params.curve[2].light_raw, 30);
  assert_int_equal(again.lamp_model.params.z_hit_pm, c.lamp_model.params.z_hit_pm);
  assert_true(Has(ErrorOf("lamp_model: {enabled: 1}\n"),
                  "my.yaml: field 'lamp_model.enabled': expected true or false"));
  assert_true(Has(ErrorOf("lamp_model: {sigma: 3}\n"), "field 'lamp_model.sigma': unknown key"));
  assert_true(Has(ErrorOf("lamp_model: {back_pct: 120}\n"),
                  "field 'lamp_model.back_pct': value 120 out of range"));
  assert_true(Has(ErrorOf("lamp_model: {curve_mm_raw: [[100, 200], [50, 100]]}\n"),
                  "field 'lamp_model.curve_mm_raw[1]': distances must increase"));
  assert_true(Has(ErrorOf("lamp_model: {saturated_raw: 600}\n"),
                  "field 'lamp_model.saturated_raw': must be below dark_raw (500 counts)"));
  assert_true(Has(ErrorOf("lamp_model: {bright_tail_pct: 60, random_pct: 40}\n"),
                  "field 'lamp_model.bright_tail_pct': bright_tail_pct + random_pct"));
  assert_true(Has(ErrorOf("lamp_model: {min_fixes: 1.5}\n"),
                  "field 'lamp_model.min_fixes': expected a whole number"));
}

// explore: exploration for mapping (--task explore); stored and read back,
// errors naming the field.
void test_explore_section(void** state) {
  (void)state;
  khep::app::Config c;
  assert_true(c.explore.params.follow_walls_first);
  khep::app::LoadConfigText(
      "drive: {mode: explore}\n"
      "explore: {walls_first: false, wall_follow_max_mm: 3000, cruise_mm_s: 80, cell_mm: 20,\n"
      "          unknown_cost: 16, max_time_s: 600, loop_close_above_mm: 70,\n"
      "          loop_close_below_mm: 30}\n",
      "my.yaml", &c);
  assert_true(c.drive_mode == khep::app::DriveMode::kExplore);
  const khep::control::ExplorerParams& p = c.explore.params;
  assert_false(p.follow_walls_first);
  assert_true(std::fabs(p.wall_follow_max_m - 3.0) < 1e-9);
  assert_true(std::fabs(p.follower.cruise_m_s - 0.08) < 1e-9);
  assert_true(std::fabs(p.cell_m - 0.02) < 1e-9);
  assert_int_equal(p.unknown_cost, 16);
  assert_int_equal(p.max_time_ms, 600000);
  khep::app::ResolveDefaults(&c);
  khep::app::Config again;
  khep::app::LoadConfigText(c.ToYaml(), "log", &again);
  assert_string_equal(again.ToYaml().c_str(), c.ToYaml().c_str());
  assert_true(Has(c.ToYaml(), "explore:\n  walls_first: false\n"));
  assert_true(Has(ErrorOf("explore: {speed: 3}\n"), "my.yaml: field 'explore.speed': unknown key"));
  assert_true(Has(ErrorOf("explore: {walls_first: 1}\n"),
                  "field 'explore.walls_first': expected true or false"));
  assert_true(Has(ErrorOf("explore: {cell_mm: 2.5}\n"),
                  "field 'explore.cell_mm': expected a whole number"));
  assert_true(Has(ErrorOf("explore: {cruise_mm_s: 900}\n"),
                  "field 'explore.cruise_mm_s': value 900 out of range"));
  assert_true(
      Has(ErrorOf("explore: {loop_close_below_mm: 60}\n"),
          "field 'explore.loop_close_below_mm': must be below loop_close_above_mm (50 mm)"));
  assert_true(Has(ErrorOf("explore: [1]\n"), "field 'explore': expected a mapping"));
}

void test_errors_name_file_and_field(void** state) {
  (void)state;
  assert_true(Has(ErrorOf("link: {buad: 9600}\n"), "my.yaml: field 'link.buad': unknown key"));
  assert_true(Has(ErrorOf("lnk: {}\n"), "my.yaml: field 'lnk': unknown key"));
  assert_true(Has(ErrorOf("link: {baud: 12345}\n"),
                  "my.yaml: field 'link.baud': 12345 is not a Khepera II rate"));
  assert_true(Has(ErrorOf("link: {protocol: morse}\n"),
                  "field 'link.protocol': expected auto, binary or stock"));
  assert_true(
      Has(ErrorOf("link: {heartbeat_ms: fast}\n"), "field 'link.heartbeat_ms': expected a number"));
  assert_true(Has(ErrorOf("link: {heartbeat_ms: 600}\n"),
                  "field 'link.heartbeat_ms': value 600 out of range"));
  assert_true(Has(ErrorOf("link: {max_retries: 2.5}\n"),
                  "field 'link.max_retries': expected a whole number"));
  assert_true(Has(ErrorOf("link: {telemetry_period_ms: 25}\n"),
                  "field 'link.telemetry_period_ms': must be a multiple of 10"));
  assert_true(Has(ErrorOf("drive: {mode: dance}\n"),
                  "field 'drive.mode': expected idle, wander, mission or explore"));
  assert_true(Has(ErrorOf("robot: {wheel_base_mm: 5000}\n"),
                  "field 'robot.wheel_base_mm': value 5000 out of range"));
  assert_true(Has(ErrorOf("robot: {ir_geometry: kiks}\n"),
                  "field 'robot.ir_geometry': expected webots or player"));
  assert_true(
      Has(ErrorOf("navigation: {mode: fastslam}\n"),
          "field 'navigation.mode': expected dead-reckoning, map-only, localise, baseline-2016 or "
          "slam, got"));
  assert_true(Has(ErrorOf("navigation: {start: maybe}\n"),
                  "field 'navigation.start': expected known or unknown"));
  assert_true(
      Has(ErrorOf("navigation: {particles: 5}\n"), "field 'navigation.particles': unknown key"));
  assert_true(Has(ErrorOf("link: [1, 2]\n"), "field 'link': expected a mapping"));
  assert_true(Has(ErrorOf("link: {baud: 9600\n"), "my.yaml: not valid YAML"));
  // Found by tests/fuzz/fuzz_config (tests/regression/issue_18_yaml_key_not_a_name):
  // a key that is a list or a mapping threw yaml-cpp's exception, not a ConfigError.
  assert_true(Has(ErrorOf("{[a]: 1}\n"), "my.yaml: field '(top level)': expected key names"));
  assert_true(Has(ErrorOf("link: {? {a: 1}: 2}\n"), "field 'link': expected key names"));
  Config c;
  try {
    khep::app::LoadConfigFile("/tmp", &c);
    fail_msg("no error");
  } catch (const ConfigError& e) {
    assert_true(Has(e.what(), "/tmp: is a directory, not a config file"));
  }
  try {
    khep::app::LoadConfigFile("/tmp/khep-no-such-config.yaml", &c);
    fail_msg("no error");
  } catch (const ConfigError& e) {
    assert_true(Has(e.what(), "/tmp/khep-no-such-config.yaml: cannot open the config file"));
  }
}

// A world that is neither a file nor a world of the repository is refused
// by name.
void test_resolve_world(void** state) {
  (void)state;
  try {
    khep::app::ResolveWorld("no-such-world");
    fail_msg("no error");
  } catch (const ConfigError& e) {
    assert_true(Has(e.what(), "world 'no-such-world'"));
  }
}

void test_durations(void** state) {
  (void)state;
  assert_int_equal(khep::app::ParseDurationMs("60s"), 60000);
  assert_int_equal(khep::app::ParseDurationMs("60"), 60000);
  assert_int_equal(khep::app::ParseDurationMs("1.5"), 1500);
  assert_int_equal(khep::app::ParseDurationMs("500ms"), 500);
  assert_int_equal(khep::app::ParseDurationMs("2m"), 120000);
  assert_int_equal(khep::app::ParseDurationMs("1h"), 3600000);
  for (const char* bad : {"", "abc", "-1s", "0", "10x", "5 s"}) {
    try {
      khep::app::ParseDurationMs(bad);
      fail_msg("'%s' accepted", bad);
    } catch (const ConfigError& e) {
      assert_true(Has(e.what(), "--duration"));
    }
  }
}

void test_map_time(void** state) {
  (void)state;
  assert_int_equal(khep::app::ParseMapTimeS("300s"), 300);
  assert_int_equal(khep::app::ParseMapTimeS("5m"), 300);
  assert_int_equal(khep::app::ParseMapTimeS("1.5min"), 90);
  assert_int_equal(khep::app::ParseMapTimeS("1s"), 1);
  assert_int_equal(khep::app::ParseMapTimeS("24h"), 24 * 3600);
  // The unit is required; zero, negative, fractions of a second and more
  // than a day are refused, naming the option and the units.
  for (const char* bad :
       {"", "300", "0s", "0m", "-5m", "1.5s", "25h", "1e9m", "5x", " 5m", "nanm", "infs"}) {
    try {
      khep::app::ParseMapTimeS(bad);
      fail_msg("'%s' accepted", bad);
    } catch (const ConfigError& e) {
      assert_true(Has(e.what(), "--map-time"));
      assert_true(Has(e.what(), "s, m or h"));
    }
  }
  Config c;
  khep::app::LoadConfigText("navigation:\n  slam_map_time_s: 120\n", "t.yaml", &c);
  assert_int_equal(c.slam_map_time_s, 120);
  assert_true(Has(c.ToYaml(), "slam_map_time_s: 120"));
  try {
    khep::app::LoadConfigText("navigation:\n  slam_map_time_s: 0\n", "t.yaml", &c);
    fail_msg("slam_map_time_s 0 accepted");
  } catch (const ConfigError& e) {
    assert_true(Has(e.what(), "navigation.slam_map_time_s"));
  }
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_valid_config),     cmocka_unit_test(test_navigation_section),
      cmocka_unit_test(test_planning_section), cmocka_unit_test(test_lamp_model_section),
      cmocka_unit_test(test_explore_section),  cmocka_unit_test(test_errors_name_file_and_field),
      cmocka_unit_test(test_resolve_world),    cmocka_unit_test(test_durations),
      cmocka_unit_test(test_map_time),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
