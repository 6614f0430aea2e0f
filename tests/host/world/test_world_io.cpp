// World files (khep::world): the shipped worlds load and are sane; bad
// worlds are refused with an error naming the file, the field and the
// problem.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>

#include "khep/pose.hpp"
#include "khep/world/grid.hpp"
#include "khep/world/world_io.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

using khep::kPi;
using khep::world::CheckRobotPlace;
using khep::world::Grid;
using khep::world::LoadWorld;
using khep::world::World;
using khep::world::WorldError;

namespace {

// Tests run in tests/: the shipped worlds are in ../tools/sim/worlds.
const char* const kWorlds[] = {"../tools/sim/worlds/iar2016.yaml", "../tools/sim/worlds/box.yaml",
                               "../tools/sim/worlds/maze.yaml"};

void test_shipped_worlds_load(void** state) {
  (void)state;
  for (const char* path : kWorlds) {
    const World w = LoadWorld(path);
    const Grid g(w.map);
    std::printf("%s: %s, %d x %d cells of %.3f m, %zu lamps\n", path, w.name.c_str(), w.map.width,
                w.map.height, w.map.resolution_m, w.food.size());
    assert_true(w.map.resolution_m == 0.01);
    assert_string_equal(CheckRobotPlace(w, w.start.x_m, w.start.y_m).c_str(), "");
    // Lamps stand on open floor: the robot fits at each, well clear of walls.
    for (const auto& l : w.food) {
      assert_string_equal(CheckRobotPlace(w, l.x_m, l.y_m).c_str(), "");
      assert_true(g.DiscContact(l.x_m, l.y_m, 0.10).penetration_m == 0);
    }
  }
}

void test_iar2016_geometry(void** state) {
  (void)state;
  const World w = LoadWorld(kWorlds[0]);
  assert_int_equal(w.map.width, 175);
  assert_int_equal(w.map.height, 102);
  assert_true(w.food.size() >= 4 && w.food.size() <= 6);
  assert_true(std::fabs(w.nest.radius_m - 0.10) < 1e-9);
  // The nest is near the bottom centre and the start pose is in it.
  assert_true(w.nest.x_m > 0.7 && w.nest.x_m < 1.0 && w.nest.y_m < 0.4);
  assert_true(std::hypot(w.start.x_m - w.nest.x_m, w.start.y_m - w.nest.y_m) < w.nest.radius_m);
  // Inner floor about 1.49 x 0.80 m: the outer walls are where the drawing has them.
  const Grid g(w.map);
  assert_true(g.BlockedAt(0.115, 0.5) && !g.BlockedAt(0.14, 0.5));
  assert_true(g.BlockedAt(1.635, 0.5) && !g.BlockedAt(1.61, 0.5));
  assert_true(std::fabs(g.Cast(0.85, 0.28, -1.5708, 1.0) - 0.17) < 0.011);
}

void test_box_is_one_by_point_eight(void** state) {
  (void)state;
  const World w = LoadWorld(kWorlds[1]);
  const Grid g(w.map);
  assert_true(std::fabs(g.Cast(0.5, 0.4, 0, 2) + g.Cast(0.5, 0.4, kPi, 2) - 1.0) < 1e-9);
  assert_true(std::fabs(g.Cast(0.5, 0.4, kPi / 2, 2) + g.Cast(0.5, 0.4, -kPi / 2, 2) - 0.8) < 1e-9);
}

// Load the bad world `name` (in host/world/worlds, from tests/) and expect
// a WorldError whose text names the file and contains every needle.
void ExpectError(const char* name, std::initializer_list<const char*> needles) {
  const std::string file = std::string("host/world/worlds/") + name;
  const char* path = file.c_str();
  try {
    (void)LoadWorld(path);
  } catch (const WorldError& e) {
    std::printf("%s\n", e.what());
    assert_non_null(std::strstr(e.what(), path));
    for (const char* n : needles) {
      if (!std::strstr(e.what(), n)) std::printf("  missing '%s'\n", n);
      assert_non_null(std::strstr(e.what(), n));
    }
    return;
  }
  fail_msg("%s loaded without error", path);
}

void test_bad_worlds_are_refused(void** state) {
  (void)state;
  ExpectError("missing_start.yaml", {"'start'", "missing"});
  ExpectError("wrong_type.yaml", {"'start.theta'", "expected a number", "north"});
  ExpectError("bad_map.yaml", {"'map'", "no_such_map.yaml"});
  ExpectError("start_in_wall.yaml", {"'start'", "overlaps a wall"});
  ExpectError("unknown_key.yaml", {"'nest.radus'", "unknown key"});
  ExpectError("food_in_wall.yaml", {"'food[1]'", "inside a wall"});
  ExpectError("not_yaml.yaml", {"not valid YAML"});
  ExpectError("out_of_range.yaml", {"'robot.wheel_base'", "value 5 m out of range [0.03, 0.1] m"});
  ExpectError("food_not_list.yaml", {"'food'", "expected a list"});
  ExpectError("does_not_exist.yaml", {"cannot open"});
  ExpectError("missing_map.yaml", {"'map'", "missing"});
  ExpectError("nest_in_wall.yaml", {"'nest'", "inside a wall"});
  ExpectError("ir_curve_one_point.yaml", {"'ir.curve'", "at least 2"});
  ExpectError("ir_curve_not_decreasing.yaml", {"'ir.curve[2]'", "raw values must decrease"});
  ExpectError("ir_curve_distance_order.yaml", {"'ir.curve[1]'", "distances must increase"});
  ExpectError("ir_curve_raw_range.yaml", {"'ir.curve[0]'", "raw 2500", "[0, 2000]"});
  ExpectError("map_is_folder.yaml", {"'map'", "is a directory"});
  ExpectError("truncated.yaml", {"(top level)", "expected a mapping", "'nam'"});
  ExpectError("empty.yaml", {"(top level)", "expected a mapping, got nothing"});
  // Found by tests/fuzz/fuzz_world (tests/regression/issue_18_*): a key
  // that is a mapping threw yaml-cpp's exception, a map that is a folder
  // threw the C++ library's from inside yaml-cpp (which leaked), a start 10^12 m away
  // converted to int out of range (UB), and 1 nm cells made the start's
  // overlap check visit 10^15 cells.
  ExpectError("key_not_a_name.yaml", {"'(top level)'", "expected key names"});
  ExpectError("map_is_a_folder.yaml", {"'map'", "maps: is a directory"});
  ExpectError("maps", {"cannot open the world file", "is a directory"});
  ExpectError("far_start.yaml", {"'start'", "not free"});
  ExpectError("tiny_resolution.yaml", {"'start'", "overlaps a wall"});
}

// Points however far from the map, or NaN, are blocked and give finite
// answers (the grid clamps cell indices before converting them).
void test_grid_far_points(void** state) {
  (void)state;
  const Grid g(LoadWorld(kWorlds[1]).map);
  const double nan = std::nan("");
  for (double x : {1e300, -1e300, 3e9, -3e9, nan}) {
    assert_true(g.BlockedAt(x, 0.4));
    assert_true(g.BlockedAt(0.5, x));
    assert_true(g.Cast(x, 0.4, 0, 0.1) == 0);
    const khep::world::Contact c = g.DiscContact(x, 0.4, 0.035);
    assert_true(std::isfinite(c.penetration_m) && c.penetration_m > 0);
  }
  // In the open, the clamped indices change nothing.
  assert_true(!g.BlockedAt(0.5, 0.4));
  assert_true(g.DiscContact(0.5, 0.4, 0.035).penetration_m == 0);
  assert_true(std::fabs(g.Cast(0.5, 0.4, 0, 2) - 0.5) < 1e-9);
}

void test_default_ir_curve(void** state) {
  (void)state;
  // Without ir.curve the simulated robot has the rnr-sdk table, a contact
  // point in front, floor 80.
  const World w = LoadWorld(kWorlds[1]);
  const auto& pts = w.ir.curve.points();
  assert_int_equal(pts.size(), 12);
  assert_int_equal(pts[0].distance_um, 0);
  assert_int_equal(pts[0].raw, 1529);
  assert_int_equal(pts[1].distance_um, 8000);
  assert_int_equal(pts[1].raw, 1023);
  assert_int_equal(pts.back().distance_um, 100000);
  assert_int_equal(pts.back().raw, 80);
  assert_int_equal(w.ir.curve_floor, 80);
}

void test_world_ir_curve_reaches_the_robot(void** state) {
  (void)state;
  const World w = LoadWorld("host/world/worlds/ir_curve.yaml");
  const auto& pts = w.ir.curve.points();
  assert_int_equal(pts.size(), 5);
  assert_int_equal(pts[2].distance_um, 12500);
  assert_int_equal(pts[2].raw, 600);
  assert_int_equal(w.ir.curve.RawAt(26250), 400);  // halfway from 12.5 mm to 40 mm
  assert_int_equal(w.ir.curve.RawAt(200000), 60);
  assert_int_equal(w.ir.curve_floor, 60);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_shipped_worlds_load),
      cmocka_unit_test(test_iar2016_geometry),
      cmocka_unit_test(test_box_is_one_by_point_eight),
      cmocka_unit_test(test_bad_worlds_are_refused),
      cmocka_unit_test(test_grid_far_points),
      cmocka_unit_test(test_default_ir_curve),
      cmocka_unit_test(test_world_ir_curve_reaches_the_robot),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
