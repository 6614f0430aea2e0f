// Scene snapshots (khep/app/scene.hpp) of a pipeline on a small walled
// box fed synthetic TELEMETRY: mission time, the particle cap and weights,
// the IR beam segments for a known reading, the mission's fields and the
// built map's version.
#include <cmath>
#include <string>
#include <vector>

#include "khep/app/pipeline.hpp"
#include "khep/app/scene.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::app::Config;
using khep::app::MakeScene;
using khep::app::Pipeline;
using khep::app::Scene;
using khep::link::LinkEvent;
using khep::link::Message;

// A 0.6 m x 0.6 m box at 10 mm, walls one cell thick, start at
// (0.3, 0.3) facing +y.
khep::app::WorldInfo BoxWorld() {
  khep::app::WorldInfo w;
  w.path = "box-test.yaml";
  w.name = "box-test";
  w.has_map = true;
  w.map_path = "box-test.pgm";
  w.map.width = w.map.height = 60;
  w.map.resolution_m = 0.01;
  w.map.cells.assign(60 * 60, khep::mapping::kMapFree);
  for (int i = 0; i < 60; i++) {
    w.map.cells[i] = w.map.cells[59 * 60 + i] = khep::mapping::kMapOccupied;
    w.map.cells[i * 60] = w.map.cells[i * 60 + 59] = khep::mapping::kMapOccupied;
  }
  w.start_x_m = 0.3;
  w.start_y_m = 0.3;
  w.start_theta_rad = M_PI / 2;
  w.nest_x_m = 0.15;
  w.nest_y_m = 0.2;
  w.nest_radius_m = 0.08;
  return w;
}

Config TestConfig(khep::app::NavMode nav, khep::app::DriveMode drive,
                  khep::app::StartKind start = khep::app::StartKind::kKnown) {
  Config c;
  khep::app::ResolveDefaults(&c);
  c.nav_mode = nav;
  c.drive_mode = drive;
  c.start = start;
  return c;
}

void Feed(Pipeline& p, const LinkEvent& e) {
  std::vector<Message> out;
  p.OnEvent(e, &out);
}

void Up(Pipeline& p) {
  khep::link::SessionUp up;
  up.protocol = khep::link::Protocol::kBinary;
  up.info.period_ms = 20;
  Feed(p, up);
}

void Tel(Pipeline& p, uint32_t t_ms, int32_t pulses, uint16_t ir2 = 0) {
  khep_telemetry t{};
  t.t_ms = t_ms;
  t.left_pulses = t.right_pulses = pulses;
  t.ir[2] = ir2;
  Feed(p, khep::link::Received{Message(t), t_ms, false});
}

void test_time_and_beam_geometry(void** state) {
  (void)state;
  Pipeline p(TestConfig(khep::app::NavMode::kDeadReckoning, khep::app::DriveMode::kIdle),
             BoxWorld());
  Up(p);
  for (uint32_t i = 0; i < 10; i++) Tel(p, 1000 + 20 * i, 0);
  Tel(p, 1200, 0, 275);
  const Scene s = MakeScene(p);
  assert_int_equal(s.t_ms, 1200);
  assert_int_equal(s.telemetry, 11);
  assert_string_equal(s.nav_mode.c_str(), "dead-reckoning");
  assert_string_equal(s.mission_state.c_str(), "-");
  assert_false(s.estimate.from_filter);
  assert_true(s.particles.empty());
  assert_int_equal(s.particles_total, 0);
  assert_false(s.true_pose.has_value());
  assert_false(s.link.has_value());
  assert_true(s.firmware_odometry.has_value());
  assert_int_equal(s.beams.size(), 8);
  // Sensor 2 read 275 after a floor of 0: referred 275 + the curve's floor
  // (80) = 355, which the rnr-sdk table (20 mm 450, 30 mm 275) puts at
  // 20 + 10 * 95 / 175 = 25.43 mm. Its mount (Webots column) is 29 mm
  // ahead, 7 mm left, facing ahead; the robot faces +y from (0.3, 0.3).
  const khep::app::SceneBeam& b = s.beams[2];
  assert_int_equal(b.raw, 275);
  assert_int_equal(b.referred, 355);
  assert_true(b.seen);
  assert_true(std::fabs(b.range_m - 0.025429) < 2e-6);
  assert_true(std::fabs(b.from.x_m - 0.293) < 1e-6);
  assert_true(std::fabs(b.from.y_m - 0.329) < 1e-6);
  assert_true(std::fabs(b.to.x_m - 0.293) < 1e-6);
  assert_true(std::fabs(b.to.y_m - (0.329 + b.range_m)) < 1e-6);
  // Nothing seen: the beam has the mapper's max range (60 mm).
  for (int k : {0, 1, 3, 4, 5, 6, 7}) {
    assert_false(s.beams[k].seen);
    assert_true(std::fabs(s.beams[k].range_m - 0.060) < 1e-9);
    const double len = std::hypot(s.beams[k].to.x_m - s.beams[k].from.x_m,
                                  s.beams[k].to.y_m - s.beams[k].from.y_m);
    assert_true(std::fabs(len - 0.060) < 1e-9);
  }
  // Sensor 6 (rear right, -29, -7 mm, facing back) points along -y.
  assert_true(std::fabs(s.beams[6].from.x_m - 0.307) < 1e-6);
  assert_true(std::fabs(s.beams[6].to.y_m - (s.beams[6].from.y_m - 0.060)) < 1e-6);
  assert_true(std::fabs(s.start.theta_rad - M_PI / 2) < 1e-12);
  assert_true(std::fabs(s.nest.x_m - 0.15) < 1e-12);
  assert_true(std::fabs(s.nest_radius_m - 0.08) < 1e-12);
}

void test_particles_capped_deterministically(void** state) {
  (void)state;
  Pipeline p(TestConfig(khep::app::NavMode::kLocalise, khep::app::DriveMode::kIdle,
                        khep::app::StartKind::kUnknown),
             BoxWorld());
  Up(p);
  // 2 mm per TELEMETRY: the filter runs its first corrections.
  for (uint32_t i = 0; i < 5; i++) Tel(p, 20 * i, static_cast<int32_t>(25 * i));
  const Scene s = MakeScene(p);
  assert_true(s.estimate.from_filter);
  assert_int_equal(s.particles_total, 5000);  // a global start uses n_max
  assert_int_equal(s.particles.size(), 2000);
  double sum = 0;
  for (const khep::app::SceneParticle& q : s.particles) {
    assert_true(q.weight > 0 && q.weight <= 1);
    assert_true(q.pose.x_m > 0 && q.pose.x_m < 0.6 && q.pose.y_m > 0 && q.pose.y_m < 0.6);
    assert_true(q.pose.theta_rad > -M_PI - 1e-9 && q.pose.theta_rad <= M_PI + 1e-9);
    sum += q.weight;
  }
  assert_true(sum > 0 && sum < 1);
  // The same cloud gives the same subsample; without the cap, every
  // particle, with weights that sum to 1.
  const Scene again = MakeScene(p);
  for (size_t i = 0; i < s.particles.size(); i++) {
    assert_true(s.particles[i].pose.x_m == again.particles[i].pose.x_m);
    assert_true(s.particles[i].weight == again.particles[i].weight);
  }
  khep::app::SceneOptions all;
  all.max_particles = 10000;
  const Scene full = MakeScene(p, all);
  assert_int_equal(full.particles.size(), 5000);
  sum = 0;
  for (const khep::app::SceneParticle& q : full.particles) sum += q.weight;
  assert_true(std::fabs(sum - 1) < 1e-9);
  // The estimate's covariance (of the heaviest cluster while the cloud is
  // wide) is in m^2, and sd_xy is its trace's root.
  assert_true(s.estimate.cov_xx_m2 > 1e-5 && s.estimate.cov_yy_m2 > 1e-5);
  assert_true(std::fabs(s.estimate.sd_xy_m -
                        std::sqrt(s.estimate.cov_xx_m2 + s.estimate.cov_yy_m2)) < 1e-6);
}

void test_mission_fields_and_map_version(void** state) {
  (void)state;
  Pipeline p(TestConfig(khep::app::NavMode::kDeadReckoning, khep::app::DriveMode::kMission),
             BoxWorld());
  Up(p);
  const uint64_t v0 = khep::app::BuiltMapVersion(p);
  assert_true(khep::app::BuiltMapImage(p).width == 0);
  // Drive 0.2 m straight (2500 pulses of 80 um) over 2 s.
  for (uint32_t i = 0; i <= 100; i++) Tel(p, 20 * i, static_cast<int32_t>(25 * i));
  const Scene s = MakeScene(p);
  assert_int_equal(s.t_ms, 2000);
  assert_string_equal(s.task.c_str(), "mission");
  assert_string_not_equal(s.mission_state.c_str(), "-");
  assert_string_equal(s.mission_state.c_str(), p.mission_state().c_str());
  assert_true(std::fabs(s.dead_reckoning.y_m - 0.5) < 1e-3);
  assert_true(std::fabs(s.estimate.pose.y_m - 0.5) < 1e-3);
  assert_true(s.food.empty());
  assert_int_equal(s.food_found, 0);
  assert_true(s.drop_offs.empty());
  assert_true(s.path.size() == p.mission()->path().size());
  assert_true(s.corners.size() <= s.path.size());
  // The grid was updated along the way: a new version and a picture of it.
  const uint64_t v1 = khep::app::BuiltMapVersion(p);
  assert_true(v1 > v0);
  assert_int_equal(s.built_map_version, v1);
  const khep::mapping::MapImage built = khep::app::BuiltMapImage(p);
  assert_true(built.width > 0 && built.height > 0);
  assert_int_equal(built.cells.size(), static_cast<size_t>(built.width) * built.height);
  // The known map is the world's, not a copy.
  const khep::mapping::MapImage* known = khep::app::KnownMap(p);
  assert_non_null(known);
  assert_ptr_equal(known, &p.world().map);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_time_and_beam_geometry),
      cmocka_unit_test(test_particles_capped_deterministically),
      cmocka_unit_test(test_mission_fields_and_map_version),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
