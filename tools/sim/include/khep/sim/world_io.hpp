// The simulator's names for the world file loader (khep::world, host/world;
// the format is described in khep/world/world_io.hpp).
#pragma once

#include "khep/sim/world.hpp"
#include "khep/world/world_io.hpp"

namespace khep::sim {

using world::CheckRobotPlace;
using world::LoadRobotFile;
using world::LoadWorld;
using world::WorldError;

}  // namespace khep::sim
