// The pipeline's stages 3-5 in closed loop with khep::sim's physics and
// sensor models (no firmware, no link): TELEMETRY and AMBIENT events are
// made from the simulated robot every 20 ms, the SET_SPEED the pipeline
// returns drives it. Checks what each navigation mode does with the stages
// (localiser on the known map, mapping from the pose in use or from true
// poses, the baseline's map rebuilds, the mission's drop-offs), that the
// pipeline refuses modes the world cannot serve, and that replaying the
// recorded events gives the same commands and outputs bit for bit.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "khep/app/pipeline.hpp"
#include "khep/sim/robot.hpp"
#include "khep/sim/world_io.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep;
using app::Config;
using app::Pipeline;
using link::LinkEvent;
using link::Message;

const char* const kIar = "../tools/sim/worlds/iar2016.yaml";
const char* const kBox = "../tools/sim/worlds/box.yaml";

Config MakeConfig(const char* world, app::NavMode mode, app::DriveMode task,
                  app::StartKind start = app::StartKind::kKnown) {
  Config c;
  app::ResolveDefaults(&c);
  c.world_path = world;
  c.nav_mode = mode;
  c.drive_mode = task;
  c.start = start;
  return c;
}

struct Command {
  uint32_t t_ms;  // the TELEMETRY it answered
  int left, right;
};

struct Loop {
  std::vector<LinkEvent> events;       // everything fed, in order
  std::vector<Command> sent;           // every SET_SPEED, in order
  std::vector<double> true_x, true_y;  // true position at each TELEMETRY
  int commands = 0;
  double worst_true_drop_m = 0;
  int drop_offs = 0;
};

// Runs seconds of closed loop; the pipeline's outputs stay in *p.
Loop RunLoop(Pipeline* p, const char* world_file, uint64_t seed, double seconds,
             app::TruthTrack* truth_out = nullptr) {
  const sim::World world = sim::LoadWorld(world_file);
  sim::SimRobot robot(world, seed);
  Loop loop;
  auto feed = [&](const LinkEvent& e) {
    loop.events.push_back(e);
    std::vector<Message> out;
    p->OnEvent(e, &out);
    for (const Message& m : out) {
      if (const auto* s = std::get_if<khep_set_speed>(&m)) {
        robot.SetWheelCommand(s->left, s->right);
        loop.commands++;
        loop.sent.push_back({static_cast<uint32_t>(p->mission_t_ms()), s->left, s->right});
      }
    }
  };
  link::SessionUp up;
  up.protocol = link::Protocol::kBinary;
  up.info.period_ms = 20;
  feed(up);
  std::ostringstream tum;
  size_t drops_seen = 0;
  const uint32_t end_ms = static_cast<uint32_t>(seconds * 1000);
  for (uint32_t t = 20; t <= end_ms; t += 20) {
    robot.RefreshSensors();
    khep_telemetry tel{};
    tel.t_ms = t;
    tel.left_pulses = robot.left_pulses();
    tel.right_pulses = robot.right_pulses();
    for (int i = 0; i < 8; i++) tel.ir[i] = robot.ir()[i];
    const sim::Pose2& pose = robot.pose();
    loop.true_x.push_back(pose.x_m);
    loop.true_y.push_back(pose.y_m);
    char line[128];
    std::snprintf(line, sizeof(line), "%.3f %.6f %.6f 0 0 0 %.6f %.6f\n", t / 1000.0, pose.x_m,
                  pose.y_m, std::sin(pose.theta_rad / 2), std::cos(pose.theta_rad / 2));
    tum << line;
    feed(link::Received{Message(tel), t, false});
    if (p->drop_offs().size() > drops_seen) {
      drops_seen = p->drop_offs().size();
      const double d = std::hypot(pose.x_m - world.nest.x_m, pose.y_m - world.nest.y_m);
      loop.worst_true_drop_m = std::fmax(loop.worst_true_drop_m, d);
      loop.drop_offs++;
    }
    if (t % 100 == 0) {
      khep_ambient a{};
      a.t_ms = t;
      for (int i = 0; i < 8; i++) a.ambient[i] = robot.ambient()[i];
      feed(link::Received{Message(a), t, false});
    }
    for (int k = 0; k < 20; ++k) robot.Step(0.001);
  }
  if (truth_out) {
    const std::string path = "/tmp/khep-test-pipeline-truth-" + std::to_string(getpid()) + ".tum";
    FILE* f = std::fopen(path.c_str(), "w");
    assert_non_null(f);
    std::fputs(tum.str().c_str(), f);
    std::fclose(f);
    std::string error;
    assert_true(truth_out->Load(path, &error));
    std::remove(path.c_str());
  }
  return loop;
}

// The value of "key: value" in a summary.
std::string Field(const std::string& summary, const std::string& key) {
  const size_t at = summary.find(key + ": ");
  if (at == std::string::npos) return "";
  const size_t from = at + key.size() + 2;
  return summary.substr(from, summary.find('\n', from) - from);
}

// Position error of the pose in use against the truth at the end.
double FinalError(const Pipeline& p, const Loop& l) {
  return std::hypot(p.estimate().x_m - l.true_x.back(), p.estimate().y_m - l.true_y.back());
}

void test_refuses_what_the_world_cannot_serve(void** state) {
  (void)state;
  app::WorldInfo none;  // no world: no map
  Config c = MakeConfig("", app::NavMode::kLocalise, app::DriveMode::kIdle);
  bool threw = false;
  try {
    Pipeline p(c, none);
  } catch (const app::ConfigError& e) {
    threw = std::string(e.what()).find("needs a world with a map") != std::string::npos;
  }
  assert_true(threw);
  c = MakeConfig("", app::NavMode::kDeadReckoning, app::DriveMode::kMission);
  threw = false;
  try {
    Pipeline p(c, none);
  } catch (const app::ConfigError& e) {
    threw = std::string(e.what()).find("--task mission") != std::string::npos;
  }
  assert_true(threw);
  const app::WorldInfo iar = app::LoadWorldInfo(kIar);
  c = MakeConfig(kIar, app::NavMode::kDeadReckoning, app::DriveMode::kIdle,
                 app::StartKind::kUnknown);
  threw = false;
  try {
    Pipeline p(c, iar);
  } catch (const app::ConfigError& e) {
    threw = std::string(e.what()).find("--start unknown") != std::string::npos;
  }
  assert_true(threw);
  // Dead reckoning with wander needs no map at all.
  Pipeline ok(MakeConfig("", app::NavMode::kDeadReckoning, app::DriveMode::kWander), none);
  assert_null(ok.mission());
}

void test_truth_track(void** state) {
  (void)state;
  const std::string path = "/tmp/khep-test-truth-" + std::to_string(getpid()) + ".tum";
  FILE* f = std::fopen(path.c_str(), "w");
  assert_non_null(f);
  // A torn last line (the simulator killed mid-write) is skipped.
  std::fputs("# khep-sim ground truth\n0.000 0.1 0.2 0 0 0 0 1\n0.010 0.2 0.3 0 0 0 1 0\n0.02", f);
  std::fclose(f);
  app::TruthTrack t;
  std::string error;
  assert_true(t.Load(path, &error));
  assert_int_equal(t.size(), 2);
  app::TruePose p;
  assert_true(t.At(0.004, &p));
  assert_true(std::fabs(p.x_m - 0.1) < 1e-12);
  assert_true(t.At(0.006, &p));
  assert_true(std::fabs(p.y_m - 0.3) < 1e-12);
  assert_true(std::fabs(std::fabs(p.theta_rad) - 3.14159265358979) < 1e-9);
  assert_false(t.At(1.0, &p));  // beyond the track
  f = std::fopen(path.c_str(), "w");
  std::fputs("0.000 0.1 0.2 0 0 0 0 1\nnot a pose\n0.010 0.2 0.3 0 0 0 1 0\n", f);
  std::fclose(f);
  assert_false(t.Load(path, &error));
  assert_true(error.find(path + ":2") != std::string::npos);
  std::remove(path.c_str());
}

void test_world_info(void** state) {
  (void)state;
  const app::WorldInfo w = app::LoadWorldInfo(kIar);
  assert_true(w.has_map);
  assert_string_equal(w.name.c_str(), "iar2016");
  assert_true(std::fabs(w.start_x_m - 0.85) < 1e-9);
  assert_true(std::fabs(w.start_theta_rad - 1.5708) < 1e-9);
  assert_true(std::fabs(w.nest_radius_m - 0.10) < 1e-9);
  assert_true(w.map.width > 100 && w.map.height > 50);
  bool threw = false;
  try {
    app::LoadWorldInfo("/nonexistent/world.yaml");
  } catch (const app::ConfigError& e) {
    threw = std::string(e.what()).find("/nonexistent/world.yaml") != std::string::npos;
  }
  assert_true(threw);
}

void test_dead_reckoning_mission_in_the_box(void** state) {
  (void)state;
  const app::WorldInfo w = app::LoadWorldInfo(kBox);
  Pipeline p(MakeConfig(kBox, app::NavMode::kDeadReckoning, app::DriveMode::kMission), w);
  std::ostringstream tum, csv;
  p.set_estimate_outputs(&tum, &csv);
  const Loop l = RunLoop(&p, kBox, 1, 60);
  const size_t steps = l.true_x.size();
  // A command for every TELEMETRY (the simulator's fast-mode lockstep).
  assert_int_equal(l.commands, steps);
  assert_non_null(p.mission());
  assert_true(p.mission()->counters().pickups >= 1);
  assert_true(p.mission()->counters().food_delivered >= 1);
  assert_int_equal(l.drop_offs, p.drop_offs().size());
  // Dead reckoning: no filter, always "confident"; the pose is odometry
  // from the start pose, so it starts exactly there.
  assert_false(p.estimate().from_filter);
  assert_int_equal(p.estimate().particles, 0);
  assert_true(p.grid() != nullptr && !p.grid()->KnownBounds().empty());
  assert_true(p.map_updates() > 100);
  // One line per TELEMETRY in both estimate outputs.
  size_t lines = 0;
  for (char ch : csv.str()) lines += ch == '\n';
  assert_int_equal(lines, steps);
  assert_true(csv.str().compare(0, 6, "0.020,") == 0);
  assert_true(tum.str().compare(0, 6, "0.020 ") == 0);
  const std::string s = p.Summary();
  assert_true(s.find("mode: dead-reckoning\n") != std::string::npos);
  assert_true(s.find("drop_off: t_s=") != std::string::npos);
  std::printf("box dead reckoning 60 s: %d food delivered, %d drop-offs, worst true %.1f mm\n",
              p.mission()->counters().food_delivered, l.drop_offs, l.worst_true_drop_m * 1e3);
}

void test_localiser_on_the_known_map(void** state) {
  (void)state;
  const app::WorldInfo w = app::LoadWorldInfo(kIar);
  Pipeline p(MakeConfig(kIar, app::NavMode::kLocalise, app::DriveMode::kMission), w);
  const Loop l = RunLoop(&p, kIar, 3, 8);
  assert_true(p.estimate().from_filter);
  assert_true(p.estimate().particles > 0);
  assert_true(p.localiser_updates() > 10);
  assert_true(std::isfinite(p.estimate().sd_xy_m) && p.estimate().sd_xy_m > 0);
  std::printf("iar2016 localise 8 s: error %.1f mm, sd %.1f mm, %u particles, %s\n",
              FinalError(p, l) * 1e3, p.estimate().sd_xy_m * 1e3, p.estimate().particles,
              p.estimate().confident ? "confident" : "not confident");
  // Known start: the first seconds of driving stay on the robot.
  assert_true(FinalError(p, l) < 0.10);
}

void test_unknown_start_spreads_the_cloud(void** state) {
  (void)state;
  const app::WorldInfo w = app::LoadWorldInfo(kIar);
  Pipeline p(
      MakeConfig(kIar, app::NavMode::kLocalise, app::DriveMode::kIdle, app::StartKind::kUnknown),
      w);
  assert_false(p.estimate().confident);
  RunLoop(&p, kIar, 3, 0.1);
  // Global localisation: the whole particle budget over free space.
  assert_true(p.estimate().particles >= 1000);
  assert_false(p.estimate().confident);
}

void test_map_only_maps_from_true_poses(void** state) {
  (void)state;
  const app::WorldInfo w = app::LoadWorldInfo(kIar);
  const Config c = MakeConfig(kIar, app::NavMode::kMapOnly, app::DriveMode::kMission);
  Pipeline live(c, w);
  app::TruthTrack truth;
  const Loop l = RunLoop(&live, kIar, 2, 30, &truth);
  // While running there is no truth: nothing is mapped.
  assert_int_equal(live.map_updates(), 0);
  // The post-pass: the same events with the truth beside them.
  Pipeline post(c, w);
  post.set_truth(&truth);
  for (const LinkEvent& e : l.events) {
    std::vector<Message> out;
    post.OnEvent(e, &out);
  }
  assert_true(post.map_updates() > 100);
  // Same decisions: the truth only feeds the mapper.
  assert_string_equal(Field(post.Summary(), "command_digest").c_str(),
                      Field(live.Summary(), "command_digest").c_str());
  assert_string_equal(Field(post.Summary(), "estimate").c_str(),
                      Field(live.Summary(), "estimate").c_str());
  // Cells the robot stood on (true poses) are free in that map.
  const mapping::OccupancyGrid& g = *post.grid();
  int free = 0, checked = 0;
  for (size_t i = 0; i < l.true_x.size(); i += 50) {
    const mapping::CellIndex c0 = g.CellAt(static_cast<int32_t>(std::lround(l.true_x[i] * 1e6)),
                                           static_cast<int32_t>(std::lround(l.true_y[i] * 1e6)));
    checked++;
    free += g.Get(c0) != mapping::kLogOddsUnknown && g.Get(c0) < 0;
  }
  assert_int_equal(free, checked);
}

void test_baseline_rebuilds_on_its_own_map(void** state) {
  (void)state;
  const app::WorldInfo w = app::LoadWorldInfo(kIar);
  Config c = MakeConfig(kIar, app::NavMode::kBaseline2016, app::DriveMode::kMission);
  c.baseline_map_period_s = 5;
  Pipeline p(c, w);
  RunLoop(&p, kIar, 4, 21);
  // Dead reckoning until the first map, then the filter on the built map,
  // restarted on every new map (at 5, 10, 15, 20 s).
  assert_int_equal(p.localiser_rebuilds(), 4);
  assert_true(p.estimate().from_filter);
  assert_true(p.map_updates() > 50);
  assert_true(p.Summary().find("localiser_rebuilds: 4\n") != std::string::npos);
}

void test_replay_of_the_events_is_identical(void** state) {
  (void)state;
  const app::WorldInfo w = app::LoadWorldInfo(kIar);
  const Config c = MakeConfig(kIar, app::NavMode::kLocalise, app::DriveMode::kMission);
  Pipeline run(c, w);
  std::ostringstream tum[3], csv[3], host[3];
  run.set_estimate_outputs(&tum[0], &csv[0]);
  run.set_trajectory_outputs(&host[0], nullptr);
  const Loop l = RunLoop(&run, kIar, 5, 20);
  for (int k = 1; k <= 2; k++) {
    Pipeline replay(c, w);
    replay.set_estimate_outputs(&tum[k], &csv[k]);
    replay.set_trajectory_outputs(&host[k], nullptr);
    std::vector<Message> cmds;
    int n = 0;
    for (const LinkEvent& e : l.events) {
      cmds.clear();
      replay.OnEvent(e, &cmds);
      n += static_cast<int>(cmds.size());
    }
    assert_int_equal(n, l.commands);
    assert_string_equal(replay.Summary().c_str(), run.Summary().c_str());
    assert_true(tum[k].str() == tum[0].str());
    assert_true(csv[k].str() == csv[0].str());
    assert_true(host[k].str() == host[0].str());
    const mapping::MapImage a = run.grid()->ToMapImage({});
    const mapping::MapImage b = replay.grid()->ToMapImage({});
    assert_true(a.cells == b.cells && a.width == b.width);
  }
}

// --mode slam --task mission (box, tuning seed 101, 20 s of mapping, 45 s
// in all): the explorer maps for slam_map_time_s, then
// the wheels stop, the best map is frozen and the mission runs on it with
// the localiser; the SLAM filter is gone. A replay switches at the same
// TELEMETRY and gives the same outputs.
void test_slam_maps_then_runs_the_mission(void** state) {
  (void)state;
  const app::WorldInfo w = app::LoadWorldInfo(kBox);
  Config c = MakeConfig(kBox, app::NavMode::kSlam, app::DriveMode::kMission);
  c.slam_map_time_s = 20;
  {
    Pipeline p(c, w);
    assert_true(p.mapping_first());
    assert_null(p.mission());
    assert_non_null(p.slam());
    assert_non_null(p.explorer());
    RunLoop(&p, kBox, 101, 19.98);
    assert_true(p.mapping_first());
    assert_null(p.mission());
    assert_string_equal(p.estimate().stage, "slam");
  }
  Pipeline run(c, w);
  std::ostringstream tum[2], csv[2];
  run.set_estimate_outputs(&tum[0], &csv[0]);
  const Loop l = RunLoop(&run, kBox, 101, 45);
  assert_false(run.mapping_first());
  const app::MappingEnd* end = run.mapping_end();
  assert_non_null(end);
  assert_int_equal(end->t_ms, 20000);
  assert_true(end->reason == "mapping time of 20 s reached");
  assert_true(end->failure.empty());
  assert_true(end->slam_updates > 0);
  assert_int_equal(run.map_updates(), end->slam_updates);  // the filter updates no more
  // The wheels are commanded to 0 at the switch, and driven again after
  // (here after 15 s: the localiser starts with the SLAM spread, 20 deg in
  // heading after 20 s of mapping, so it is not confident, and the mission
  // relocalises after low_confidence_tight_ms).
  bool stop_at_switch = false, driven_after = false;
  for (const Command& k : l.sent) {
    if (k.t_ms == 20000) stop_at_switch = k.left == 0 && k.right == 0;
    if (k.t_ms > 20000 && (k.left != 0 || k.right != 0)) driven_after = true;
  }
  assert_true(stop_at_switch);
  assert_true(driven_after);
  // The localiser and the mission on the frozen map; the filter is freed.
  assert_null(run.slam());
  assert_non_null(run.mission());
  assert_non_null(run.localiser());
  assert_non_null(run.localisability());
  assert_true(run.world().map_from_file);
  assert_string_not_equal(run.estimate().stage, "slam");
  const mapping::MapImage& m = run.slam_map();
  assert_true(m.width > 0 && m.height > 0);
  assert_true(m.cells == run.world().map.cells);
  // The frozen map covers the nest (unknown floor where slam saw none).
  const int nx = static_cast<int>(std::floor((w.nest_x_m - m.origin_x_m) / m.resolution_m));
  const int ny = static_cast<int>(std::floor((w.nest_y_m - m.origin_y_m) / m.resolution_m));
  assert_true(nx >= 0 && ny >= 0 && nx < m.width && ny < m.height);
  const std::string sum = run.Summary();
  assert_string_equal(Field(sum, "mapping_end_s").c_str(), "20.000");
  assert_string_equal(Field(sum, "mapping_end").c_str(), "mapping time of 20 s reached");
  assert_true(!Field(sum, "slam_map").empty());
  // The replay switches at the same TELEMETRY: the same commands and map.
  Pipeline replay(c, w);
  replay.set_estimate_outputs(&tum[1], &csv[1]);
  std::vector<Message> cmds;
  for (const LinkEvent& e : l.events) {
    cmds.clear();
    replay.OnEvent(e, &cmds);
  }
  assert_string_equal(replay.Summary().c_str(), sum.c_str());
  assert_true(csv[1].str() == csv[0].str());
  assert_true(replay.slam_map().cells == m.cells);
}

// The mission after mapping needs a world for the start pose and the nest.
void test_slam_mission_needs_a_world(void** state) {
  (void)state;
  try {
    Pipeline p(MakeConfig("", app::NavMode::kSlam, app::DriveMode::kMission), app::WorldInfo());
    fail_msg("accepted");
  } catch (const app::ConfigError& e) {
    assert_non_null(std::strstr(e.what(), "--mode slam --task mission"));
    assert_non_null(std::strstr(e.what(), "nest"));
  }
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_refuses_what_the_world_cannot_serve),
      cmocka_unit_test(test_truth_track),
      cmocka_unit_test(test_world_info),
      cmocka_unit_test(test_dead_reckoning_mission_in_the_box),
      cmocka_unit_test(test_localiser_on_the_known_map),
      cmocka_unit_test(test_unknown_start_spreads_the_cloud),
      cmocka_unit_test(test_map_only_maps_from_true_poses),
      cmocka_unit_test(test_baseline_rebuilds_on_its_own_map),
      cmocka_unit_test(test_replay_of_the_events_is_identical),
      cmocka_unit_test(test_slam_maps_then_runs_the_mission),
      cmocka_unit_test(test_slam_mission_needs_a_world),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
