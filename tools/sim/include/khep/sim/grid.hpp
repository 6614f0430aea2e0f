// The simulator's names for the arena's walls (khep::world::Grid), which its
// physics and sensors cast rays into and collide with.
#pragma once

#include "khep/world/grid.hpp"

namespace khep::sim {

using world::Contact;
using world::Grid;

}  // namespace khep::sim
