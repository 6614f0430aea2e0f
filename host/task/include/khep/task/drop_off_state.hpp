// The drop-off: what the robot does on arriving at the nest, and the
// dropoff_ms pause there that delivers the carried food as a whole.
//
// The drop-off pose is only as good as the estimate, so arriving with an
// estimate EstimateTrust does not find dropoff_sure() means relocalising
// first (and coming back); arriving with nothing on board (every site was
// missed) goes straight on to the next round.
#pragma once

#include <cstdint>
#include <vector>

#include "khep/task/mission_context.hpp"

namespace khep::task {

class DropOffState {
 public:
  enum class Arrival : uint8_t {
    kRelocalise,  // the estimate is not good enough to drop off on
    kNextRound,   // nothing to deliver
    kDropOff,     // pause and deliver
  };
  // At the nest centre with `carried` items on board; the checks in this
  // order.
  static Arrival OnArrival(bool dropoff_sure, int carried) {
    if (!dropoff_sure) return Arrival::kRelocalise;
    if (carried == 0) return Arrival::kNextRound;
    return Arrival::kDropOff;
  }

  // The pause begins, at the pose estimate `pose`.
  void Start(const Pose2& pose) { pose_ = pose; }
  // The pause is over.
  bool Due(const MissionContext& ctx, uint32_t state_ms) const {
    return ctx.Elapsed(state_ms) >= ctx.config.dropoff_ms;
  }
  // Delivers the carried food: counts it and the round, records and reports
  // the drop-off (ctx.out.drop_off), and makes every site available again.
  DropOff Finish(MissionContext& ctx);

  // Every completed drop-off, in order.
  const std::vector<DropOff>& drop_offs() const { return drop_offs_; }

 private:
  Pose2 pose_;  // the estimate when the pause began
  std::vector<DropOff> drop_offs_;
};

}  // namespace khep::task
