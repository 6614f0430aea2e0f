// The simulator's names for the world format (khep::world, host/world) and
// the shared vocabulary (khep/pose.hpp): a world file's contents and the
// simulated robot it describes.
#pragma once

#include "khep/pose.hpp"
#include "khep/world/world.hpp"

namespace khep::sim {

using khep::kDegToRad;
using khep::kIrCount;
using khep::kPi;
using khep::Pose2;
using world::AmbientParams;
using world::DefaultIrPoses;
using world::IrParams;
using world::IrPose;
using world::Lamp;
using world::MakeWorld;
using world::Nest;
using world::RobotParams;
using world::SlipParams;
using world::World;

}  // namespace khep::sim
