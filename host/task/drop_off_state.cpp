#include "khep/task/drop_off_state.hpp"

namespace khep::task {

DropOff DropOffState::Finish(MissionContext& ctx) {
  const int food = ctx.sites.carried();
  ctx.counters.food_delivered += food;
  ++ctx.counters.rounds;
  DropOff d;
  d.t_ms = ctx.now_ms;
  d.pose = pose_;
  d.nest_distance_m = Distance_m(PositionOf(pose_), ctx.config.nest.centre);
  d.food = food;
  d.round = ctx.counters.rounds;
  drop_offs_.push_back(d);
  ctx.out.drop_off = d;
  ctx.sites.ReleaseAll();
  return d;
}

}  // namespace khep::task
