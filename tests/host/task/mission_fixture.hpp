// A mission context on a walled box arena, for the tests of the mission's
// state units: each unit is driven alone on given inputs, without the state
// machine around it.
#pragma once

#include <cstdint>

#include "khep/task/mission_context.hpp"

namespace khep::testing {

inline constexpr double kBoxW_m = 1.2, kBoxH_m = 0.7;  // 1 cm cells, walls 2 cells thick

inline mapping::MapImage BoxArena() {
  mapping::MapImage m;
  m.width = 120;
  m.height = 70;
  m.resolution_m = 0.01;
  m.cells.assign(static_cast<size_t>(m.width) * m.height, 0);
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      if (x < 2 || y < 2 || x >= m.width - 2 || y >= m.height - 2) {
        m.cells[static_cast<size_t>(y) * m.width + x] = 100;
      }
    }
  }
  return m;
}

inline task::MissionConfig BoxConfig() {
  task::MissionConfig c;
  c.nest.centre = {0.25, 0.35};
  return c;
}

// The context of one step: robot time, pose, encoders, confidence.
struct ContextFixture {
  explicit ContextFixture(const task::MissionConfig& c = BoxConfig()) : ctx(c) {
    ctx.SetMap(BoxArena());
  }
  // Makes the step at t_ms with the robot at pose (estimate = truth).
  task::MissionContext& At(uint32_t t_ms, Pose2 pose, bool confident = true) {
    ctx.now_ms = t_ms;
    ctx.in.t_ms = t_ms;
    ctx.in.estimate.pose = pose;
    ctx.in.estimate.confident = confident;
    ctx.in.has_ambient = false;
    ctx.in.key_press = false;
    ctx.pose = pose;
    ctx.out = task::Outputs{};
    return ctx;
  }

  task::MissionContext ctx;
};

}  // namespace khep::testing
