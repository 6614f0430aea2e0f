// Committed arenas and robot variants (tools/sim/worlds, tools/sim/robots):
// every file loads through the one loader (khep::world), a bad robot file
// is refused naming the file and the field, a robot file replaces the
// world's simulated robot whole, and the variants change what the
// simulated sensors read (curve2's 264 counts at 20 mm, one ray against
// seven at an oblique wall). Runs in tests/ (khep_add_test).

#include <dirent.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>
#include <vector>

#include "khep/sim/robot.hpp"
#include "khep/sim/world_io.hpp"
#include "khep/world/grid.hpp"
#include "sim_test_world.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

using khep::sim::LoadRobotFile;
using khep::sim::LoadWorld;
using khep::sim::Pose2;
using khep::sim::SimRobot;
using khep::sim::World;
using khep::sim::WorldError;
using khep::sim::testing::QuietBox;

namespace {

const char kWorldDir[] = "../tools/sim/worlds/";
const char kRobotDir[] = "../tools/sim/robots/";
const char kBadDir[] = "sim/robots/";

// The .yaml files of dir, sorted.
std::vector<std::string> YamlFiles(const char* dir) {
  std::vector<std::string> out;
  DIR* d = opendir(dir);
  if (!d) return out;
  while (const dirent* e = readdir(d)) {
    const std::string n = e->d_name;
    if (n.size() > 5 && n.compare(n.size() - 5, 5, ".yaml") == 0) out.push_back(n);
  }
  closedir(d);
  std::sort(out.begin(), out.end());
  return out;
}

bool Has(const std::vector<std::string>& v, const char* name) {
  return std::find(v.begin(), v.end(), name) != v.end();
}

void test_every_world_loads(void** state) {
  (void)state;
  const std::vector<std::string> files = YamlFiles(kWorldDir);
  for (const char* n : {"iar2016.yaml", "maze.yaml", "box.yaml", "widebox.yaml", "tworooms.yaml",
                        "lroom.yaml", "pillars.yaml"}) {
    if (!Has(files, n)) fail_msg("%s%s is missing", kWorldDir, n);
  }
  int away = 0;
  for (const std::string& n : files) {
    const World w = LoadWorld(kWorldDir + n);
    std::printf("%-14s map %d x %d, %zu lamps, start %.2f m from the nest\n", n.c_str(),
                w.map.width, w.map.height, w.food.size(),
                std::hypot(w.start.x_m - w.nest.x_m, w.start.y_m - w.nest.y_m));
    assert_true(w.map.width > 0 && w.map.height > 0);
    assert_true(!w.food.empty());
    assert_true(w.robot_path.empty());
    // Every lamp reachable without touching a wall (the robot's centre
    // within the lamp's reach).
    const khep::world::Grid g(w.map);
    for (const auto& l : w.food)
      assert_true(g.DiscContact(l.x_m, l.y_m, w.robot.body_radius_m).penetration_m == 0);
    if (std::hypot(w.start.x_m - w.nest.x_m, w.start.y_m - w.nest.y_m) > w.nest.radius_m) away++;
  }
  // At least one arena starts the robot away from its nest.
  assert_true(away >= 1);
}

void test_tworooms_has_a_door(void** state) {
  (void)state;
  const World w = LoadWorld(std::string(kWorldDir) + "tworooms.yaml");
  const khep::world::Grid g(w.map);
  // The wall between the rooms at x = 0.8, free only through the door
  // (y 0.29..0.51: 0.22 m, three robot radii).
  assert_true(g.BlockedAt(0.80, 0.15) && g.BlockedAt(0.80, 0.65));
  assert_true(!g.BlockedAt(0.80, 0.30) && !g.BlockedAt(0.80, 0.50));
  assert_true(g.BlockedAt(0.80, 0.285) && g.BlockedAt(0.80, 0.515));
  // The start in the right room, the nest in the left one.
  assert_true(w.start.x_m > 0.8 && w.nest.x_m < 0.8);
}

void test_every_robot_file_loads(void** state) {
  (void)state;
  const std::vector<std::string> files = YamlFiles(kRobotDir);
  for (const char* n : {"nominal.yaml", "curve2.yaml", "wide-cone.yaml", "narrow-cone.yaml",
                        "one-ray.yaml", "seven-rays.yaml", "gain-spread.yaml", "sloppy.yaml"}) {
    if (!Has(files, n)) fail_msg("%s%s is missing", kRobotDir, n);
  }
  for (const std::string& n : files) {
    for (const char* arena : {"iar2016.yaml", "tworooms.yaml"}) {
      World w = LoadWorld(std::string(kWorldDir) + arena);
      LoadRobotFile(kRobotDir + n, &w);
      assert_string_equal(w.robot_path.c_str(), (kRobotDir + n).c_str());
      assert_string_equal((w.robot_name + ".yaml").c_str(), n.c_str());
      assert_int_equal(w.seed, 1);
      SimRobot r(w, 3);  // builds: the sensors refresh once
      (void)r;
    }
  }
}

void test_nominal_is_the_default_robot(void** state) {
  (void)state;
  World plain = LoadWorld(std::string(kWorldDir) + "box.yaml");
  World nominal = plain;
  LoadRobotFile(std::string(kRobotDir) + "nominal.yaml", &nominal);
  assert_int_equal(nominal.ir.rays, plain.ir.rays);
  assert_true(nominal.ir.cone_rad == plain.ir.cone_rad);
  assert_true(nominal.ir.gain_sigma == plain.ir.gain_sigma);
  assert_true(nominal.slip.noise_m_per_sqrt_m == plain.slip.noise_m_per_sqrt_m);
  assert_true(nominal.robot.wheel_base_m == plain.robot.wheel_base_m);
  assert_int_equal(nominal.ir.curve.points().size(), plain.ir.curve.points().size());
  // Same robot, same seed: the same sensor readings.
  SimRobot a(plain, 5), b(nominal, 5);
  for (int k = 0; k < khep::kIrCount; ++k) assert_int_equal(a.ir()[k], b.ir()[k]);
}

void test_robot_file_replaces_the_worlds_robot(void** state) {
  (void)state;
  // The world's own robot keys (3 rays, 40 degrees) give way to the robot
  // file's, and what the file leaves out is the default, not the world's.
  World w = LoadWorld(std::string(kBadDir) + "world_with_robot.yaml");
  assert_int_equal(w.ir.rays, 3);
  assert_int_equal(w.seed, 42);
  LoadRobotFile(std::string(kRobotDir) + "seven-rays.yaml", &w);
  assert_int_equal(w.ir.rays, 7);
  assert_true(std::fabs(w.ir.cone_rad - 30 * khep::kDegToRad) < 1e-12);
  assert_int_equal(w.seed, 42);
  assert_string_equal(w.robot_name.c_str(), "seven-rays");
}

// LoadRobotFile(sim/robots/NAME) over the world must throw a WorldError
// naming the file and holding every needle, and leave the world as it was.
void ExpectRefused(const char* name, std::initializer_list<const char*> needles,
                   const char* world = "box.yaml") {
  const std::string file = std::string(kBadDir) + name;
  World w = LoadWorld(std::string(kWorldDir) + world);
  try {
    LoadRobotFile(file, &w);
  } catch (const WorldError& e) {
    std::printf("%s\n", e.what());
    assert_non_null(std::strstr(e.what(), file.c_str()));
    for (const char* n : needles) {
      if (!std::strstr(e.what(), n)) std::printf("  missing '%s'\n", n);
      assert_non_null(std::strstr(e.what(), n));
    }
    assert_int_equal(w.ir.rays, 5);
    assert_true(w.robot_path.empty());
    return;
  }
  fail_msg("%s loaded without error", file.c_str());
}

void test_bad_robot_files_are_refused(void** state) {
  (void)state;
  ExpectRefused("bad_unknown_key.yaml", {"field 'ir.cone'", "unknown key", "cone_deg"});
  ExpectRefused("bad_rays.yaml", {"field 'ir.rays'", "out of range [1, 64]", "rays"});
  ExpectRefused("bad_seed.yaml", {"field 'noise.seed'", "no seed"});
  ExpectRefused("bad_curve.yaml", {"field 'ir.curve[2]'", "raw values must decrease"});
  ExpectRefused("bad_top_key.yaml", {"field 'start'", "unknown key"});
  ExpectRefused("bad_type.yaml", {"field 'noise.slip'", "expected a number", "m per sqrt(m)"});
  ExpectRefused("bad_radius.yaml", {"field 'robot.radius'", "start pose does not fit", "maze"},
                "maze.yaml");
  ExpectRefused("bad_yaml.yaml", {"not valid YAML"});
  ExpectRefused("bad_name.yaml", {"field 'name'", "one word", "'my robot'"});
  ExpectRefused("no_such_robot.yaml", {"cannot open the robot file"});
  ExpectRefused("", {"cannot open the robot file", "directory"});
}

// The robot facing the x = 1.0 wall of a quiet 1.0 x 0.8 m box, its front
// sensors (29 mm ahead) d_mm from it along their axis.
Pose2 FacingWall(double d_mm) { return Pose2{1.0 - 0.029 - d_mm / 1000, 0.4, 0}; }

World QuietWith(const char* robot_file, const Pose2& at) {
  World w = QuietBox(1.0, 0.8, at);
  LoadRobotFile(std::string(kRobotDir) + robot_file, &w);
  // The variant's model, without its per-sensor spread and noise.
  w.ir.gain_sigma = 0;
  w.ir.floor_sigma = 0;
  w.ir.mult_noise = 0;
  w.ir.floor_noise = 0;
  return w;
}

void test_curve2_reads_the_second_data_set(void** state) {
  (void)state;
  const World nominal = QuietWith("nominal.yaml", FacingWall(20));
  const World curve2 = QuietWith("curve2.yaml", FacingWall(20));
  SimRobot n(nominal, 1), c(curve2, 1);
  std::printf("at 20 mm: nominal %.1f (sensor %d), curve2 %.1f (sensor %d)\n", n.IrNominal(2),
              n.ir()[2], c.IrNominal(2), c.ir()[2]);
  // The axis ray reads the curve; the cone's side rays see the wall a
  // little further off (their hits projected on the axis give the same
  // distance), so the nominal sensor reads its table's 450 and curve2 264.
  assert_true(std::fabs(n.IrNominal(2) - 450) < 1);
  assert_true(std::fabs(c.IrNominal(2) - 264) < 1);
  assert_true(std::abs(c.ir()[2] - 264) <= 1);
  // Far from any wall both read their own floor.
  SimRobot nf(QuietWith("nominal.yaml", Pose2{0.5, 0.4, 0}), 1);
  SimRobot cf(QuietWith("curve2.yaml", Pose2{0.5, 0.4, 0}), 1);
  assert_int_equal(nf.ir()[2], 80);
  assert_int_equal(cf.ir()[2], 36);
}

// Marks cells [ix0, ix1) x [iy0, iy1) of w's map as wall.
void AddBlock(World* w, int ix0, int ix1, int iy0, int iy1) {
  for (int iy = iy0; iy < iy1; ++iy)
    for (int ix = ix0; ix < ix1; ++ix)
      w->map.cells[static_cast<size_t>(iy) * w->map.width + ix] = khep::mapping::kMapOccupied;
}

void test_ray_count_changes_a_wall_end(void** state) {
  (void)state;
  // The end of a wall beside front sensor 2's axis (the sensor at (0.529,
  // 0.407) facing +x; the wall x 0.55..0.62, from y 0.42 up, 13 mm to the
  // left of the axis), as a door jamb passes a robot: the one ray along the
  // axis misses it, the seven rays of the cone see it with their left ones.
  const Pose2 at{0.5, 0.4, 0};
  World one_w = QuietWith("one-ray.yaml", at);
  World seven_w = QuietWith("seven-rays.yaml", at);
  World five_w = QuietWith("nominal.yaml", at);
  for (World* w : {&one_w, &seven_w, &five_w}) AddBlock(w, 57, 64, 44, 61);
  SimRobot one(one_w, 1), seven(seven_w, 1), five(five_w, 1);
  std::printf("wall end beside the axis: one ray %.1f, five %.1f, seven %.1f\n", one.IrNominal(2),
              five.IrNominal(2), seven.IrNominal(2));
  assert_true(std::fabs(one.IrNominal(2) - 80) < 1e-9);
  assert_true(seven.IrNominal(2) > 83);
  assert_true(std::fabs(five.IrNominal(2) - seven.IrNominal(2)) > 1);
  // An oblique flat wall (sensor 2 at 50 degrees to the x = 1.0 wall, 40 mm
  // along its axis): every ray sees it, one ray reads the curve at 40 mm,
  // the cones a few counts more (their near side weighs more on a convex
  // curve).
  const double th = 50 * khep::kDegToRad;
  const double sx = 0.029 * std::cos(th) - 0.007 * std::sin(th);
  const Pose2 oblique{1.0 - 0.040 * std::cos(th) - sx, 0.4, th};
  SimRobot one_o(QuietWith("one-ray.yaml", oblique), 1);
  SimRobot seven_o(QuietWith("seven-rays.yaml", oblique), 1);
  std::printf("oblique wall: one ray %.1f, seven %.1f\n", one_o.IrNominal(2), seven_o.IrNominal(2));
  assert_true(std::fabs(one_o.IrNominal(2) - 190) < 1);
  assert_true(seven_o.IrNominal(2) > one_o.IrNominal(2) + 2);
  // Square to the wall every ray count reads the table.
  SimRobot one_sq(QuietWith("one-ray.yaml", FacingWall(30)), 1);
  SimRobot seven_sq(QuietWith("seven-rays.yaml", FacingWall(30)), 1);
  assert_true(std::fabs(one_sq.IrNominal(2) - 275) < 1);
  assert_true(std::fabs(seven_sq.IrNominal(2) - 275) < 1);
}

void test_cone_width_changes_a_post(void** state) {
  (void)state;
  // A 30 x 40 mm post 41..71 mm ahead of front sensor 2 and 13 mm to the
  // left of its axis: a 60 degree cone reaches it, a 10 degree one does not.
  const Pose2 at{0.5, 0.4, 0};
  World wide = QuietWith("wide-cone.yaml", at);
  World narrow = QuietWith("narrow-cone.yaml", at);
  assert_true(std::fabs(wide.ir.cone_rad - 60 * khep::kDegToRad) < 1e-12);
  assert_true(std::fabs(narrow.ir.cone_rad - 10 * khep::kDegToRad) < 1e-12);
  // Cells x 0.57..0.60, y 0.42..0.46 (origin -0.02, 10 mm cells).
  for (World* w : {&wide, &narrow}) AddBlock(w, 59, 62, 44, 48);
  SimRobot w(wide, 1), n(narrow, 1);
  std::printf("post beside the axis: wide %.1f, narrow %.1f\n", w.IrNominal(2), n.IrNominal(2));
  assert_true(w.IrNominal(2) > 100);
  assert_true(std::fabs(n.IrNominal(2) - 80) < 1e-9);
}

void test_sloppy_wheels_are_off_the_nominal(void** state) {
  (void)state;
  World w = LoadWorld(std::string(kWorldDir) + "widebox.yaml");
  LoadRobotFile(std::string(kRobotDir) + "sloppy.yaml", &w);
  assert_true(std::fabs(w.robot.wheel_base_m - 0.056) < 1e-12);
  assert_true(std::fabs(w.robot.pulse_m - 0.00008333) < 1e-12);
  assert_true(std::fabs(w.slip.noise_m_per_sqrt_m - 0.009) < 1e-12);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_every_world_loads),
      cmocka_unit_test(test_tworooms_has_a_door),
      cmocka_unit_test(test_every_robot_file_loads),
      cmocka_unit_test(test_nominal_is_the_default_robot),
      cmocka_unit_test(test_robot_file_replaces_the_worlds_robot),
      cmocka_unit_test(test_bad_robot_files_are_refused),
      cmocka_unit_test(test_curve2_reads_the_second_data_set),
      cmocka_unit_test(test_ray_count_changes_a_wall_end),
      cmocka_unit_test(test_cone_width_changes_a_post),
      cmocka_unit_test(test_sloppy_wheels_are_off_the_nominal),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
