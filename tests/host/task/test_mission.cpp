// task/mission: the food-collection state machine on scripted events and in
// closed loop with the kinematic simulation (tests/host/control/
// unicycle_sim.hpp) in a walled box, with lamps seen by a fake ambient model
// (the rnr-sdk 50 W lamp table of hardware sheet section 3).
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "khep/task/mission.hpp"
#include "mission_fixture.hpp"
#include "unicycle_sim.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::Pose2;
using khep::testing::UnicycleSim;
namespace control = khep::control;

constexpr double kW = 1.2, kH = 0.7;  // box, metres
constexpr int kStepMs = 20;
const Point2 kNest{0.25, 0.35};

khep::mapping::MapImage BoxMap() { return khep::testing::BoxArena(); }

// Fraction of the dark-to-bright range one lamp removes at d_mm (linear
// through the rnr-sdk table read against dark 500, bright 50).
double LampFraction(double d_mm) {
  static const double kD[] = {0, 75, 100, 200, 550, 900, 2000};
  static const double kF[] = {1.0, 425 / 450.0, 400 / 450.0, 250 / 450.0, 100 / 450.0, 50 / 450.0,
                              0};
  if (d_mm >= 2000) return 0;
  for (int i = 1; i < 7; ++i) {
    if (d_mm <= kD[i])
      return kF[i - 1] + (d_mm - kD[i - 1]) / (kD[i] - kD[i - 1]) * (kF[i] - kF[i - 1]);
  }
  return 0;
}

struct World {
  UnicycleSim sim;
  Mission mission;
  std::vector<Point2> lamps;
  uint32_t t_ms = 1000;
  bool confident = true;
  double sd_xy_m = 0;      // the estimate's spread (0: no covariance given)
  Point2 estimate_offset;  // added to the true pose to make the estimate
  bool key = false;
  Outputs out;
  // The IR floors, as khep::state keeps them for the mission.
  khep::control::IrBaseline ir_floor;
  std::vector<std::string> states;  // every state entered, in order
  std::vector<double> true_dropoff_m;

  explicit World(const MissionConfig& c = Config()) : mission(c, BoxMap()) {
    sim.pose = {kNest.x_m, kNest.y_m, 0};
    sim.walls = {{0.02, 0.02, kW - 0.02, 0.02},
                 {kW - 0.02, 0.02, kW - 0.02, kH - 0.02},
                 {kW - 0.02, kH - 0.02, 0.02, kH - 0.02},
                 {0.02, kH - 0.02, 0.02, 0.02}};
  }
  static MissionConfig Config() {
    MissionConfig c;
    c.nest.centre = kNest;
    return c;
  }

  // Ambient light as khep-sim models it: each sensor (at the IR poses)
  // receives 0.1 + 0.9 cos(angle off its axis) of a lamp, which acts like
  // the lamp at distance d / sqrt(gain), and lamps combine as a product of
  // the dark fractions they leave. No walls occlude here.
  AmbientReadings Ambient() const {
    static const double kDark[8] = {480, 500, 470, 510, 490, 460, 500, 520};
    static const double kPose[8][3] = {{15, 27, 63},   {22, 21, 34},   {29, 7, 0},
                                       {29, -7, 0},    {22, -21, -36}, {15, -27, -68},
                                       {-29, -7, 180}, {-29, 7, 180}};
    AmbientReadings a{};
    const double c = std::cos(sim.pose.theta_rad), s = std::sin(sim.pose.theta_rad);
    for (int i = 0; i < 8; ++i) {
      const double sx = sim.pose.x_m + (c * kPose[i][0] - s * kPose[i][1]) * 1e-3;
      const double sy = sim.pose.y_m + (s * kPose[i][0] + c * kPose[i][1]) * 1e-3;
      const double h = sim.pose.theta_rad + kPose[i][2] * khep::kPi / 180;
      double dark_left = 1;
      for (const Point2& l : lamps) {
        const double dx = l.x_m - sx, dy = l.y_m - sy, d = std::hypot(dx, dy);
        const double cosang = d > 1e-9 ? (dx * std::cos(h) + dy * std::sin(h)) / d : 1;
        const double g = 0.1 + 0.9 * std::fmax(0.0, cosang);
        dark_left *= 1 - LampFraction(d * 1e3 / std::sqrt(g));
      }
      a[i] = static_cast<uint16_t>(std::lround(kDark[i] - (kDark[i] - 50) * (1 - dark_left)));
    }
    return a;
  }

  const Outputs& Step() {
    Inputs in;
    in.t_ms = t_ms;
    in.left_pulses = sim.left_pulses();
    in.right_pulses = sim.right_pulses();
    in.ir = sim.Ir();
    ir_floor.Update(in.ir, kStepMs);
    in.ir_signal = ir_floor.Signals(in.ir);
    in.has_ambient = t_ms % 100 == 0;  // AMBIENT at 10 Hz
    if (in.has_ambient) in.ambient = Ambient();
    in.estimate.pose = sim.pose;
    in.estimate.pose.x_m += estimate_offset.x_m;
    in.estimate.pose.y_m += estimate_offset.y_m;
    in.estimate.confident = confident;
    in.estimate.covariance[0] = in.estimate.covariance[4] = sd_xy_m * sd_xy_m / 2;
    in.key_press = key;
    key = false;
    out = mission.Step(in);
    if (states.empty() || states.back() != out.state_name) states.push_back(out.state_name);
    if (out.drop_off) {
      true_dropoff_m.push_back(std::hypot(sim.pose.x_m - kNest.x_m, sim.pose.y_m - kNest.y_m));
    }
    sim.Step(out.wheels, kStepMs);
    t_ms += kStepMs;
    return out;
  }
  // Step until pred() or timeout_ms of robot time; returns pred().
  template <typename Pred>
  bool RunUntil(Pred pred, uint32_t timeout_ms) {
    const uint32_t end = t_ms + timeout_ms;
    while (t_ms < end) {
      Step();
      if (pred()) return true;
    }
    return false;
  }
  void Run(uint32_t ms) {
    RunUntil([] { return false; }, ms);
  }
  bool Visited(const char* s) const {
    for (const auto& x : states) {
      if (x == s) return true;
    }
    return false;
  }
};

void test_starts_exploring_for_the_first_food(void** state) {
  (void)state;
  World w;
  w.Run(3000);
  assert_string_equal(w.out.state_name, "explore_first");
  assert_true(w.out.goal.has_value());
  assert_true(w.out.path_version >= 1);
  assert_true(w.mission.coverage().seen_count() > 0);
  assert_true(std::hypot(w.sim.pose.x_m - kNest.x_m, w.sim.pose.y_m - kNest.y_m) > 0.05);
  assert_int_equal(w.out.counters.rounds, 0);
}

// A key press is food: 2 s pause, a site, round 1, delivery at the nest;
// the key-press site is dark when visited again, and is forgotten after
// max_misses arrivals there.
void test_key_press_food_pickup_pause_and_delivery(void** state) {
  (void)state;
  World w;
  w.Run(4000);
  w.key = true;
  w.Step();
  assert_string_equal(w.out.state_name, "pick_up");
  assert_int_equal(w.out.counters.key_presses, 1);
  const uint32_t pause_start = w.t_ms - kStepMs;
  w.Run(400);
  assert_int_equal(w.out.wheels.left, 0);
  assert_int_equal(w.out.wheels.right, 0);
  assert_true(w.RunUntil([&] { return std::string(w.out.state_name) != "pick_up"; }, 3000));
  const uint32_t paused = w.t_ms - kStepMs - pause_start;
  assert_true(paused >= 2000 && paused <= 2000 + kStepMs);
  assert_int_equal(w.out.counters.pickups, 1);
  assert_int_equal(w.out.counters.food_known, 1);
  assert_int_equal(w.out.counters.food_carried, 1);
  assert_true(w.out.replanned.has_value());  // replanned when food was collected
  assert_int_equal(w.out.counters.replans_food_collected, 1);
  assert_string_equal(w.out.state_name, "explore");

  assert_true(w.RunUntil([&] { return w.out.drop_off.has_value(); }, 180000));
  const DropOff d = *w.out.drop_off;
  std::printf("key press: delivered at t=%u ms, estimated %.1f mm, true %.1f mm from the nest\n",
              d.t_ms, d.nest_distance_m * 1e3, w.true_dropoff_m.back() * 1e3);
  assert_int_equal(d.food, 1);
  assert_int_equal(d.round, 1);
  assert_true(d.nest_distance_m < 0.012);
  assert_true(w.true_dropoff_m.back() < 0.02);
  assert_true(w.Visited("return_to_nest"));
  assert_true(w.Visited("drop_off"));
  // The drop-off pause, then a replan for the next round.
  w.Step();
  assert_int_equal(w.out.counters.rounds, 1);
  assert_int_equal(w.out.counters.food_delivered, 1);
  assert_int_equal(w.out.counters.food_carried, 0);
  assert_int_equal(w.out.counters.replans_drop_off, 1);
  // The dark key-press site: missed twice, then forgotten -> explore_first.
  assert_true(w.RunUntil([&] { return w.out.counters.food_known == 0; }, 240000));
  assert_int_equal(w.out.counters.food_missed, 2);
  w.Step();
  assert_string_equal(w.out.state_name, "explore_first");
  assert_true(w.sim.min_wall_clearance_m > 0);
}

// Two lamps: found by exploring, homed on, collected, delivered round after
// round; each drop-off within 2 cm of the nest (the estimate is the truth
// here), and no wall contact.
void test_lamps_collected_round_after_round(void** state) {
  (void)state;
  World w;
  w.lamps = {{0.95, 0.2}, {0.9, 0.55}};
  int first_food_ms = -1;
  int both_rounds = 0;
  int max_food_round = 0;
  const uint32_t start = w.t_ms;
  while (w.t_ms - start < 600000) {
    w.Step();
    if (first_food_ms < 0 && w.out.pick_up) first_food_ms = static_cast<int>(w.t_ms - start);
    if (w.out.pick_up) {
      double best = 1e9;
      for (const Point2& l : w.lamps)
        best = std::fmin(best, std::hypot(l.x_m - w.out.pick_up->position.x_m,
                                          l.y_m - w.out.pick_up->position.y_m));
      assert_true(best < 0.06);  // the site is placed at the lamp
    }
    if (w.out.drop_off) {
      max_food_round = std::max(max_food_round, w.out.drop_off->food);
      both_rounds += w.out.drop_off->food == 2;
    }
  }
  const Counters& c = w.out.counters;
  double worst = 0;
  for (double d : w.true_dropoff_m) worst = std::fmax(worst, d);
  std::printf(
      "lamps: first food at %d ms; 10 min: %d rounds, %d delivered (%d rounds with both), "
      "%d pickups, %d missed, %d replans (%d food, %d drop-off, %d off-path), "
      "%d unstuck, %d avoidance steps, worst drop-off %.1f mm, min wall clearance %.1f mm\n",
      first_food_ms, c.rounds, c.food_delivered, both_rounds, c.pickups, c.food_missed, c.replans,
      c.replans_food_collected, c.replans_drop_off, c.replans_off_path, c.unstuck,
      c.avoidance_steps, worst * 1e3, w.sim.min_wall_clearance_m * 1e3);
  assert_true(first_food_ms > 0);
  assert_true(w.Visited("homing"));
  assert_true(w.Visited("go_to_food"));
  assert_int_equal(c.food_known, 2);
  assert_true(c.rounds >= 5);
  assert_int_equal(max_food_round, 2);
  assert_true(both_rounds >= c.rounds - 2);
  assert_int_equal(static_cast<int>(w.true_dropoff_m.size()), c.rounds);
  assert_true(worst < 0.02);
  assert_true(w.sim.min_wall_clearance_m > 0);
  assert_int_equal(c.relocalisations, 0);
}

void test_off_path_triggers_a_replan(void** state) {
  (void)state;
  World w;
  assert_true(w.RunUntil([&] { return w.out.follow == control::FollowMode::kTrack; }, 10000));
  const int before = w.out.counters.replans_off_path;
  // Localisation jumps 8 cm sideways: the robot is now far off its path.
  const double th = w.sim.pose.theta_rad;
  w.estimate_offset = {-0.08 * std::sin(th), 0.08 * std::cos(th)};
  w.Step();
  assert_int_equal(w.out.counters.replans_off_path, before + 1);
  assert_true(w.out.replanned.has_value());
  assert_int_equal(static_cast<int>(*w.out.replanned), static_cast<int>(ReplanReason::kOffPath));
  // The new path starts at the (estimated) robot position.
  const Point2 p0 = w.mission.path().front();
  assert_true(std::hypot(p0.x_m - (w.sim.pose.x_m + w.estimate_offset.x_m),
                         p0.y_m - (w.sim.pose.y_m + w.estimate_offset.y_m)) < 0.01);
  w.Run(200);
  assert_int_equal(w.out.counters.replans_off_path, before + 1);  // once, not every step
}

// Lost: the mission stops using its pose estimate. It drives straight on
// to a wall the IR sees and follows it; wrong estimates change nothing it
// does; once confident again it resumes the interrupted state with a replan.
void test_low_confidence_follows_a_wall_then_resumes(void** state) {
  (void)state;
  std::vector<control::WheelCommand> cmds[2];
  for (int k = 0; k < 2; ++k) {
    World w;
    w.Run(3000);
    assert_string_equal(w.out.state_name, "explore_first");
    w.confident = false;
    w.Run(900);
    assert_string_equal(w.out.state_name, "explore_first");  // not yet: 1 s hysteresis
    assert_true(w.RunUntil([&] { return std::string(w.out.state_name) == "relocalise"; }, 500));
    assert_int_equal(w.out.counters.relocalisations, 1);
    // The estimate is wrong in a different way in each run.
    w.estimate_offset = k == 0 ? Point2{0.3, -0.1} : Point2{-0.2, 0.25};
    const size_t seen = w.mission.coverage().seen_count();
    double moved_m = 0, near_wall_s = 0;
    for (int i = 0; i < 1500; ++i) {  // 30 s
      const khep::Pose2 before = w.sim.pose;
      w.Step();
      cmds[k].push_back(w.out.wheels);
      assert_string_equal(w.out.state_name, "relocalise");
      assert_false(w.out.goal.has_value());  // no place chosen from the estimate
      moved_m += std::hypot(w.sim.pose.x_m - before.x_m, w.sim.pose.y_m - before.y_m);
      if (w.sim.Clearance() < 0.04) near_wall_s += kStepMs * 1e-3;
    }
    std::printf(
        "lost %d: moved %.2f m, %.1f s of 30 within 40 mm of a wall, min clearance %.1f mm\n", k,
        moved_m, near_wall_s, w.sim.min_wall_clearance_m * 1e3);
    assert_int_equal(w.mission.coverage().seen_count(), seen);  // no coverage while lost
    assert_true(moved_m > 1.0);                                 // driving, not spinning on the spot
    assert_true(near_wall_s > 15);                              // mostly along the walls
    assert_true(w.sim.min_wall_clearance_m > 0.004);
    w.estimate_offset = {};  // found again
    w.confident = true;
    w.Run(900);
    assert_string_equal(w.out.state_name, "relocalise");
    assert_true(w.RunUntil([&] { return std::string(w.out.state_name) == "explore_first"; }, 500));
    assert_int_equal(w.out.counters.replans_low_confidence, 1);
    assert_int_equal(w.out.counters.relocalise_failures, 0);
  }
  assert_true(cmds[0] == cmds[1]);  // the IR decides, not the estimate
}

// Still lost after every bout along the walls: a turn away from the wall
// between bouts, then give up (counted) and resume the task, which finds
// itself lost again after the usual hysteresis.
void test_relocalise_bouts_then_gives_up(void** state) {
  (void)state;
  MissionConfig c = World::Config();
  c.wall_follow.follow_max_m = 0.3;
  c.relocalise_attempts = 2;
  World w(c);
  w.Run(3000);
  w.confident = false;
  assert_true(w.RunUntil([&] { return std::string(w.out.state_name) == "relocalise"; }, 1500));
  bool turned_in_place = false;
  assert_true(w.RunUntil(
      [&] {
        turned_in_place |= w.out.wheels.left == -w.out.wheels.right && w.out.wheels.left != 0;
        return w.out.counters.relocalise_failures == 1;
      },
      90000));
  assert_true(turned_in_place);
  assert_true(std::string(w.out.state_name) != "relocalise");
  assert_true(w.RunUntil([&] { return w.out.counters.relocalisations == 2; }, 2000));
}

// Not confident beside a wall: the IR is informative there, so the task
// drives on for low_confidence_wall_ms before relocalising; in open floor
// it relocalises after low_confidence_ms.
void test_not_confident_beside_a_wall_drives_on(void** state) {
  (void)state;
  MissionConfig c = World::Config();
  c.low_confidence_wall_ms = 4000;
  c.wall_follow.seen_signal = 0;  // every reading counts: always "beside a wall"
  World w(c);
  w.Run(3000);
  w.confident = false;
  w.Run(3000);
  assert_string_equal(w.out.state_name, "explore_first");
  assert_true(w.RunUntil([&] { return std::string(w.out.state_name) == "relocalise"; }, 2000));
  World v;  // seen_signal as usual: in open floor at the nest
  v.Run(3000);
  v.confident = false;
  assert_true(v.RunUntil([&] { return std::string(v.out.state_name) == "relocalise"; }, 1500));
}

void test_tight_cloud_keeps_driving_before_relocalising(void** state) {
  (void)state;
  World w;
  w.Run(3000);
  assert_string_equal(w.out.state_name, "explore_first");
  // Not confident, but a tight cloud: the filter needs motion to settle, so
  // the mission drives on for low_confidence_tight_ms...
  w.confident = false;
  w.sd_xy_m = 0.02;
  w.Run(10000);
  assert_string_equal(w.out.state_name, "explore_first");
  assert_int_equal(w.out.counters.relocalisations, 0);
  // ...and relocalises once that has passed.
  assert_true(w.RunUntil([&] { return std::string(w.out.state_name) == "relocalise"; }, 6000));
  // A wide cloud relocalises after the short hysteresis.
  World v;
  v.Run(3000);
  v.confident = false;
  v.sd_xy_m = 0.05;
  assert_true(v.RunUntil([&] { return std::string(v.out.state_name) == "relocalise"; }, 1500));
}

void test_stall_triggers_unstuck_then_replan(void** state) {
  (void)state;
  World w;
  assert_true(w.RunUntil([&] { return w.out.follow == control::FollowMode::kTrack; }, 10000));
  w.Run(500);
  w.sim.stalled = true;
  assert_true(w.RunUntil([&] { return std::string(w.out.state_name) == "unstuck"; }, 2000));
  assert_int_equal(w.out.counters.unstuck, 1);
  w.sim.stalled = false;
  w.Step();
  assert_true(w.out.wheels.left < 0 || w.out.wheels.right < 0 || w.sim.left_units > 0);
  assert_true(w.RunUntil([&] { return std::string(w.out.state_name) != "unstuck"; }, 6000));
  assert_string_equal(w.out.state_name, "explore_first");
  assert_true(w.out.counters.replans_unstuck >= 1 || w.out.counters.explore_legs >= 1);
}

void test_no_drop_off_until_confident(void** state) {
  (void)state;
  World w;
  w.Run(4000);
  w.key = true;
  w.Step();
  assert_true(
      w.RunUntil([&] { return std::string(w.out.state_name) == "return_to_nest"; }, 120000));
  // Lost just before home: it relocalises, comes back, and only then drops off.
  assert_true(w.RunUntil(
      [&] { return std::hypot(w.sim.pose.x_m - kNest.x_m, w.sim.pose.y_m - kNest.y_m) < 0.1; },
      60000));
  w.confident = false;
  assert_true(w.RunUntil([&] { return std::string(w.out.state_name) == "relocalise"; }, 5000));
  assert_int_equal(w.out.counters.rounds, 0);
  w.confident = true;
  assert_true(w.RunUntil([&] { return w.out.drop_off.has_value(); }, 60000));
  assert_true(w.true_dropoff_m.back() < 0.02);
  assert_int_equal(w.out.counters.relocalisations, 1);
}

// Not confident (say the heading spread is wide) but the position is tight,
// shortly after the flag was last seen: the nest is a position, so it drops
// off; a wide position relocalises; and so does a tight one when the flag
// has not been seen for dropoff_recent_ms (a tight cluster of a cloud that
// has lost track may be anywhere).
void test_drop_off_on_a_tight_position(void** state) {
  (void)state;
  struct Case {
    double sd_m;
    uint32_t recent_ms;
    bool drops;
  };
  for (const Case k : {Case{0.02, 20000, true}, Case{0.05, 20000, false}, Case{0.02, 0, false}}) {
    MissionConfig c = World::Config();
    c.dropoff_recent_ms = k.recent_ms;
    World w(c);
    w.Run(4000);
    w.key = true;
    w.Step();
    assert_true(
        w.RunUntil([&] { return std::string(w.out.state_name) == "return_to_nest"; }, 120000));
    assert_true(w.RunUntil(
        [&] { return std::hypot(w.sim.pose.x_m - kNest.x_m, w.sim.pose.y_m - kNest.y_m) < 0.1; },
        60000));
    w.confident = false;
    w.sd_xy_m = k.sd_m;
    const bool dropped = w.RunUntil([&] { return w.out.drop_off.has_value(); }, 15000);
    if (k.drops) {
      assert_true(dropped);
      assert_true(w.true_dropoff_m.back() < 0.1);
    } else {
      assert_false(dropped);
      assert_true(w.out.counters.relocalisations >= 1);
    }
  }
}

// The estimate jumps (the filter switched clusters) just before the nest:
// no drop-off for dropoff_settled_ms after it, however confident; then it
// drops off as usual.
void test_no_drop_off_right_after_a_jump(void** state) {
  (void)state;
  for (const uint32_t settled_ms : {5000u, 0u}) {  // 0: the gate off, for contrast
    MissionConfig c = World::Config();
    c.dropoff_settled_ms = settled_ms;
    World w(c);
    w.Run(4000);
    w.key = true;
    w.Step();
    assert_true(
        w.RunUntil([&] { return std::string(w.out.state_name) == "return_to_nest"; }, 120000));
    assert_true(w.RunUntil(
        [&] { return std::hypot(w.sim.pose.x_m - kNest.x_m, w.sim.pose.y_m - kNest.y_m) < 0.05; },
        60000));
    w.estimate_offset = {0.05, 0};  // one step 5 cm away, then back
    w.Step();
    w.estimate_offset = {};
    const uint32_t jump_ms = w.t_ms;
    assert_true(w.RunUntil([&] { return w.out.drop_off.has_value(); }, 60000));
    const uint32_t after_ms = w.t_ms - jump_ms;
    std::printf("jump: settle %u ms: drop-off %u ms after the jump\n", settled_ms, after_ms);
    std::printf("  true distance from the nest %.1f mm\n", w.true_dropoff_m.back() * 1e3);
    if (settled_ms > 0) {
      assert_true(after_ms >= settled_ms + c.dropoff_ms);
      assert_true(w.true_dropoff_m.back() < 0.02);
    } else {  // may drop off on the jumped estimate itself
      assert_true(after_ms < 5000 + c.dropoff_ms);
    }
  }
}

// Confident but never sure to be in the nest (the spread is too wide): each
// refused drop-off is a retry of the same return (back to the wall, across
// again), and after return_max_retries the return is abandoned with the
// food still on board; the next trip home is a new return. Counted in the
// counters every step reports.
void test_return_abandoned_after_its_retries(void** state) {
  (void)state;
  MissionConfig c = World::Config();
  c.return_max_retries = 2;
  c.nest.centre = {0.30, 0.35};  // in the open: 28 cm from the nearest wall
  World w(c);
  w.Run(4000);
  w.key = true;
  w.Step();
  assert_true(
      w.RunUntil([&] { return std::string(w.out.state_name) == "return_to_nest"; }, 120000));
  assert_int_equal(w.out.counters.returns_started, 1);
  w.sd_xy_m = 0.08;  // 3.03 x 57 mm per axis: never within 10 cm
  assert_true(w.RunUntil([&] { return w.out.counters.returns_abandoned == 1; }, 240000));
  const Counters& k = w.out.counters;
  assert_int_equal(k.returns_started, 1);
  assert_int_equal(k.returns_completed, 0);
  assert_int_equal(k.returns_retried, 1);
  assert_int_equal(k.return_retries, 2);
  assert_int_equal(k.rounds, 0);
  assert_int_equal(w.out.counters.food_carried, 1);
  assert_true(w.true_dropoff_m.empty());
  // Sure again: the next trip home is return 2, and it drops off.
  w.sd_xy_m = 0.01;
  assert_true(w.RunUntil([&] { return w.out.drop_off.has_value(); }, 240000));
  assert_int_equal(w.out.counters.returns_started, 2);
  assert_int_equal(w.out.counters.returns_completed, 1);
  assert_int_equal(w.out.counters.returns_abandoned, 1);
  assert_true(w.true_dropoff_m.back() < 0.1);
}

// Same inputs, same outputs: two runs give identical wheel commands.
void test_deterministic(void** state) {
  (void)state;
  uint64_t h[2] = {1469598103934665603ull, 1469598103934665603ull};
  for (int k = 0; k < 2; ++k) {
    World w;
    w.lamps = {{0.95, 0.2}};
    for (int i = 0; i < 5000; ++i) {
      const Outputs& o = w.Step();
      h[k] = (h[k] ^ static_cast<uint16_t>(o.wheels.left)) * 1099511628211ull;
      h[k] = (h[k] ^ static_cast<uint16_t>(o.wheels.right)) * 1099511628211ull;
    }
  }
  assert_true(h[0] == h[1]);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_starts_exploring_for_the_first_food),
      cmocka_unit_test(test_key_press_food_pickup_pause_and_delivery),
      cmocka_unit_test(test_lamps_collected_round_after_round),
      cmocka_unit_test(test_off_path_triggers_a_replan),
      cmocka_unit_test(test_low_confidence_follows_a_wall_then_resumes),
      cmocka_unit_test(test_relocalise_bouts_then_gives_up),
      cmocka_unit_test(test_not_confident_beside_a_wall_drives_on),
      cmocka_unit_test(test_tight_cloud_keeps_driving_before_relocalising),
      cmocka_unit_test(test_stall_triggers_unstuck_then_replan),
      cmocka_unit_test(test_no_drop_off_until_confident),
      cmocka_unit_test(test_drop_off_on_a_tight_position),
      cmocka_unit_test(test_no_drop_off_right_after_a_jump),
      cmocka_unit_test(test_return_abandoned_after_its_retries),
      cmocka_unit_test(test_deterministic),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
