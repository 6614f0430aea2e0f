// Built when tools/sim/pil (libunicorn) is not available: no ROM, no --image.
#include "robot_code.hpp"

namespace khep::sim::internal {

std::unique_ptr<RobotCode> MakeStock(SimRobot* robot) { return MakePlainStock(robot); }

std::unique_ptr<RobotCode> MakeImage(const std::string&, std::string* err) {
  *err = "this khep-sim was built without processor in the loop (tools/sim/pil, libunicorn-dev)";
  return nullptr;
}

bool HavePil() { return false; }

}  // namespace khep::sim::internal
