// The drop-off: what the robot does on arriving at the nest, and the
// dropoff_ms pause there that delivers the carried food as a whole.
//
// The drop-off pose is only as good as the estimate, so arriving with an
// estimate EstimateTrust does not find dropoff_sure() means a retry (the
// mission goes back to the best-seen wall near the nest, LaunchPoint, and
// crosses again, or relocalises when the estimate is not confident);
// one only settling after a jump means waiting where it stands; arriving
// with nothing on board (every site was missed) goes straight on to the
// next round.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "khep/task/mission_context.hpp"

namespace khep::task {

class DropOffState {
 public:
  enum class Arrival : uint8_t {
    kRetry,      // the estimate is not good enough to drop off on
    kWait,       // it will be once it has settled after a jump: stand still
    kNextRound,  // nothing to deliver
    kDropOff,    // pause and deliver
  };
  // At the nest centre with `carried` items on board (EstimateTrust's
  // dropoff_sure() and dropoff_settling()); the checks in this order.
  static Arrival OnArrival(bool dropoff_sure, bool settling, int carried) {
    if (!dropoff_sure) return settling ? Arrival::kWait : Arrival::kRetry;
    if (carried == 0) return Arrival::kNextRound;
    return Arrival::kDropOff;
  }

  // How well the pose can be checked at p, as "seen" for choosing where to
  // cross to the nest from: the known map's distance (m) from p to the
  // nearest wall, when that wall is within the IR sensors' reach of a robot
  // standing there (kSeenMin_m .. kSeenMax_m from its centre: clear of the
  // planner's inflation, within about 5 cm of the body); nothing otherwise.
  // The one place the measure comes from, so a localisability layer can
  // replace it.
  static constexpr double kSeenMin_m = 0.05;
  static constexpr double kSeenMax_m = 0.075;
  static std::optional<double> WallSeen_m(const mapping::MapImage& map, Point2 p);
  // Where a retry crosses to the nest from: the seen cell (WallSeen_m)
  // nearest the nest centre within kLaunchSearch_m of it, so the crossing
  // is the shortest from a place where the IR has just checked the pose;
  // nothing when the nest centre is itself seen, or no cell is.
  static constexpr double kLaunchSearch_m = 0.6;
  static std::optional<Point2> LaunchPoint(const MissionContext& ctx);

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
