// control/explorer on hand-made occupancy grids and IR signals: the wall is
// followed first, the follow ends when the loop round it closes (or its
// budget is used), then the frontier toward the unknown side is chosen, and
// exploration ends with the wheels stopped when no frontier is left. Loop
// closing on a fake uncertainty, a doubted pose, the progress watchdog,
// bounded memory and a replay giving the same commands.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "khep/control/explorer.hpp"
#include "khep/mapping/occupancy_grid.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::control;
using khep::Pose2;
using khep::mapping::CellIndex;
using khep::mapping::OccupancyGrid;

constexpr int kStepMs = 20;
constexpr int32_t kResUm = 5000;

// Cells of [x0, x1) x [y0, y1) (metres) set free or occupied.
void Fill(OccupancyGrid* g, double x0, double y0, double x1, double y1, bool occupied) {
  for (double y = y0; y < y1 - 1e-9; y += kResUm * 1e-6) {
    for (double x = x0; x < x1 - 1e-9; x += kResUm * 1e-6) {
      const CellIndex c = g->CellAt(static_cast<int32_t>(std::lround(x * 1e6 + kResUm / 2)),
                                    static_cast<int32_t>(std::lround(y * 1e6 + kResUm / 2)));
      g->Set(c, occupied ? g->l_max() : g->l_min());
    }
  }
}

// A 0.6 x 0.5 m room, floor known, walls 10 mm thick on every side but
// (open_right) the right one, beyond which nothing is known.
OccupancyGrid Room(bool open_right) {
  OccupancyGrid g(kResUm);
  Fill(&g, 0, 0, 0.6, 0.5, false);
  Fill(&g, -0.01, -0.01, 0.61, 0, true);
  Fill(&g, -0.01, 0.5, 0.61, 0.51, true);
  Fill(&g, -0.01, 0, 0, 0.5, true);
  if (!open_right) Fill(&g, 0.6, 0, 0.61, 0.5, true);
  return g;
}

struct Driver {
  Explorer x;
  ExploreInputs in;
  std::vector<WheelCommand> sent;
  explicit Driver(const ExplorerParams& p) : x(p) {
    in.t_ms = 1000;
    in.pose = {0.15, 0.25, 0};
  }
  // One sample: time on, both encoders on by pulses (straight travel).
  WheelCommand Step(const OccupancyGrid& g, int pulses = 0) {
    in.left_pulses += pulses;
    in.right_pulses += pulses;
    const WheelCommand c = x.Step(in, g);
    sent.push_back(c);
    in.t_ms += kStepMs;
    return c;
  }
};

IrSignals WallOnTheRight() {
  IrSignals s{};
  s[5] = 200;
  s[4] = 60;
  return s;
}

void test_follows_the_wall_first(void** state) {
  (void)state;
  const OccupancyGrid g = Room(true);
  Driver d{ExplorerParams()};
  d.in.ir_signal = WallOnTheRight();
  const WheelCommand c = d.Step(g);
  assert_true(d.x.phase() == ExplorePhase::kWallFollow);
  for (int i = 0; i < 50; ++i) d.Step(g, 20);
  assert_true(d.x.phase() == ExplorePhase::kWallFollow);
  assert_false(d.x.goal().has_value());  // no frontier while walls come first
  const WheelCommand last = d.sent.back();
  assert_true(last.left > 0 && last.right > 0);  // along the wall
  (void)c;
  assert_true(d.x.Followed({0.15, 0.25}));
  assert_int_equal(d.x.counters().wall_follows, 1);
}

// Round a 0.3 m square beside its wall: the follow ends when the robot is
// back on cells it followed at least revisit_min_age_m before.
void test_follow_ends_when_the_loop_closes(void** state) {
  (void)state;
  const OccupancyGrid g = Room(true);
  Driver d{ExplorerParams()};
  d.in.ir_signal = WallOnTheRight();
  const double step_m = 0.002;  // 25 pulses of 0.08 mm
  double s_m = 0;
  auto on_square = [](double s) {
    const double side = 0.3, t = std::fmod(s, 4 * side);
    if (t < side) return Pose2{0.1 + t, 0.1, 0};
    if (t < 2 * side) return Pose2{0.4, 0.1 + t - side, 1.5708};
    if (t < 3 * side) return Pose2{0.4 - (t - 2 * side), 0.4, 3.1416};
    return Pose2{0.1, 0.4 - (t - 3 * side), -1.5708};
  };
  d.in.pose = on_square(0);
  d.Step(g);
  while (d.x.phase() == ExplorePhase::kWallFollow && s_m < 3.0) {
    s_m += step_m;
    d.in.pose = on_square(s_m);
    d.Step(g, 25);
  }
  assert_true(d.x.phase() == ExplorePhase::kFrontier);
  assert_int_equal(d.x.counters().loops_closed, 1);
  // Once round (1.2 m) and revisit_end_m more, less the cell the revisit
  // begins in.
  assert_true(s_m > 1.2 && s_m < 1.2 + 0.2);
  assert_true(d.x.anchors().size() >= 6);  // every 0.15 m along the wall
}

void test_then_the_frontier_toward_the_unknown(void** state) {
  (void)state;
  const OccupancyGrid g = Room(true);
  ExplorerParams p;
  p.wall_follow_max_m = 0.1;  // a short follow, then frontiers
  Driver d{p};
  d.in.ir_signal = WallOnTheRight();
  for (int i = 0; i < 200 && d.x.phase() == ExplorePhase::kWallFollow; ++i) d.Step(g, 25);
  assert_true(d.x.phase() == ExplorePhase::kFrontier);
  d.in.ir_signal = {};
  for (int i = 0; i < 5 && !d.x.goal(); ++i) d.Step(g);
  assert_true(d.x.goal().has_value());
  // The open side is the right one: the goal is there, the route inside.
  assert_true(d.x.goal()->x_m > 0.5);
  assert_true(std::fabs(d.x.goal()->y_m - 0.25) < 0.2);
  assert_true(d.x.path().size() >= 2);
  assert_int_equal(d.x.counters().legs, 1);
  // Driving toward it.
  const WheelCommand c = d.Step(g);
  assert_true(c.left + c.right != 0 || c.left != c.right);
}

void test_ends_when_no_frontier_is_left(void** state) {
  (void)state;
  const OccupancyGrid g = Room(false);
  ExplorerParams p;
  p.follow_walls_first = false;
  Driver d{p};
  bool moved = false;
  for (int i = 0; i < 500 && !d.x.done(); ++i) {
    const WheelCommand c = d.Step(g);
    moved |= c.left != 0 || c.right != 0;
  }
  assert_true(d.x.done());
  assert_false(moved);  // nothing to go to
  assert_true(d.x.end_reason().find("no frontier left") != std::string::npos);
  // Stopped, and it stays so.
  for (int i = 0; i < 10; ++i) {
    const WheelCommand c = d.Step(g);
    assert_int_equal(c.left, 0);
    assert_int_equal(c.right, 0);
  }
  assert_true(d.x.events().back().find("done: explored: no frontier left; wheels stopped") !=
              std::string::npos);
}

// The loop-closing hook: above loop_close_above_mm the explorer goes back
// to an anchor of its wall follow, farther than loop_min_distance_m;
// below loop_close_below_mm it explores on.
void test_loop_closing_on_a_fake_uncertainty(void** state) {
  (void)state;
  const OccupancyGrid g = Room(true);
  ExplorerParams p;
  p.wall_follow_max_m = 0.5;
  Driver d{p};
  d.in.ir_signal = WallOnTheRight();
  d.in.pose = {0.1, 0.08, 0};
  // Along the bottom wall, 0.5 m, anchors every 0.15 m.
  for (int i = 0; i < 400 && d.x.phase() == ExplorePhase::kWallFollow; ++i) {
    d.in.pose.x_m = std::min(0.5, d.in.pose.x_m + 0.002);
    d.Step(g, 25);
  }
  assert_true(d.x.phase() == ExplorePhase::kFrontier);
  assert_true(d.x.anchors().size() >= 3);
  d.in.ir_signal = {};
  d.in.pose = {0.5, 0.4, 3.1416};
  d.Step(g);
  assert_true(d.x.phase() == ExplorePhase::kFrontier);  // 0 mm: no loop to close
  d.in.uncertainty_mm = 80;
  d.Step(g);
  assert_true(d.x.phase() == ExplorePhase::kLoopClose);
  assert_int_equal(d.x.counters().loop_closings, 1);
  const Point2 goal = *d.x.goal();
  assert_true(std::hypot(goal.x_m - 0.5, goal.y_m - 0.4) >= p.loop_min_distance_m);
  assert_true(goal.y_m < 0.1);  // on the stretch followed
  // Still high: on its way. Down below the lower bound: exploring again.
  d.in.uncertainty_mm = 40;
  d.Step(g);
  assert_true(d.x.phase() == ExplorePhase::kLoopClose);
  d.in.uncertainty_mm = 10;
  d.Step(g);
  assert_true(d.x.phase() == ExplorePhase::kFrontier);
  // Arriving at the anchor: along its wall for loop_follow_m, then frontiers.
  d.in.uncertainty_mm = 80;
  d.in.pose = {0.5, 0.4, 3.1416};
  d.Step(g);
  assert_true(d.x.phase() == ExplorePhase::kLoopClose);
  d.in.pose = {d.x.goal()->x_m, d.x.goal()->y_m, 0};
  d.in.ir_signal = WallOnTheRight();
  d.Step(g);
  assert_true(d.x.phase() == ExplorePhase::kLoopFollow);
  for (int i = 0; i < 400 && d.x.phase() == ExplorePhase::kLoopFollow; ++i) d.Step(g, 25);
  assert_true(d.x.phase() == ExplorePhase::kFrontier);
}

void test_doubted_pose_follows_a_wall(void** state) {
  (void)state;
  const OccupancyGrid g = Room(true);
  ExplorerParams p;
  p.follow_walls_first = false;
  Driver d{p};
  d.Step(g);
  d.Step(g);
  assert_true(d.x.phase() == ExplorePhase::kFrontier);
  d.in.pose_trusted = false;
  d.Step(g, 25);
  assert_true(d.x.phase() == ExplorePhase::kWallFollow);
  assert_false(d.x.goal().has_value());
  d.in.ir_signal = WallOnTheRight();
  for (int i = 0; i < 50; ++i) d.Step(g, 25);
  assert_false(d.x.Followed({0.15, 0.25}));  // no marks from a doubted pose
  d.in.pose_trusted = true;
  for (int i = 0; i < 200 && d.x.phase() == ExplorePhase::kWallFollow; ++i) d.Step(g, 25);
  assert_true(d.x.phase() == ExplorePhase::kFrontier);
}

// Wheels turning to and fro with the body in place (encoders net zero):
// the watchdog backs off and turns.
void test_no_progress_starts_a_manoeuvre(void** state) {
  (void)state;
  const OccupancyGrid g = Room(true);
  ExplorerParams p;
  p.stall.window_ms = 60000;  // the stall detector alone would not see it in time
  Driver d{p};
  d.in.ir_signal = WallOnTheRight();
  d.Step(g);
  for (int i = 0; i < 400 && d.x.phase() != ExplorePhase::kUnstuck; ++i) {
    // Turning in place: one wheel on, the other back.
    d.in.left_pulses += (i / 20) % 2 ? 10 : -10;
    d.in.right_pulses -= (i / 20) % 2 ? 10 : -10;
    d.Step(g);
  }
  assert_true(d.x.phase() == ExplorePhase::kUnstuck);
  assert_int_equal(d.x.counters().unstucks, 1);
  assert_true(d.x.events().back().find("no progress") != std::string::npos);
}

// Whatever arrives, memory stays bounded: a pose doubted and trusted again
// 300 times makes two events each; at most kMaxEvents are kept,
// the rest counted.
void test_events_are_bounded(void** state) {
  (void)state;
  const OccupancyGrid g = Room(true);
  ExplorerParams p;
  p.follow_walls_first = false;
  Driver d{p};
  d.in.ir_signal = WallOnTheRight();
  for (int cycle = 0; cycle < 300; ++cycle) {
    d.in.pose_trusted = false;
    d.Step(g, 25);
    d.in.pose_trusted = true;
    for (int i = 0; i < 200 && d.x.phase() == ExplorePhase::kWallFollow; ++i) d.Step(g, 25);
  }
  assert_int_equal(d.x.events().size(), Explorer::kMaxEvents);
  assert_true(d.x.events_not_kept() >= 600 - Explorer::kMaxEvents);
  assert_true(d.x.blacklist().size() <= Explorer::kMaxBlacklist);
  assert_true(d.x.anchors().size() <= p.max_anchors);
}

void test_same_inputs_same_commands(void** state) {
  (void)state;
  const OccupancyGrid g = Room(true);
  ExplorerParams p;
  p.wall_follow_max_m = 0.1;
  std::vector<WheelCommand> runs[2];
  for (auto& out : runs) {
    Driver d{p};
    d.in.ir_signal = WallOnTheRight();
    for (int i = 0; i < 300; ++i) {
      if (i == 100) d.in.ir_signal = {};
      d.in.pose.x_m += 0.001 * (d.sent.empty() ? 0 : d.sent.back().left + d.sent.back().right) / 40;
      d.Step(g, d.sent.empty() ? 0 : (d.sent.back().left + d.sent.back().right) / 2);
    }
    out = d.sent;
  }
  assert_int_equal(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) assert_true(runs[0][i] == runs[1][i]);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_follows_the_wall_first),
      cmocka_unit_test(test_follow_ends_when_the_loop_closes),
      cmocka_unit_test(test_then_the_frontier_toward_the_unknown),
      cmocka_unit_test(test_ends_when_no_frontier_is_left),
      cmocka_unit_test(test_loop_closing_on_a_fake_uncertainty),
      cmocka_unit_test(test_doubted_pose_follows_a_wall),
      cmocka_unit_test(test_no_progress_starts_a_manoeuvre),
      cmocka_unit_test(test_events_are_bounded),
      cmocka_unit_test(test_same_inputs_same_commands),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
