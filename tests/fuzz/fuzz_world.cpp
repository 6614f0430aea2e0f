// libFuzzer target for the world file reader (host/world: LoadWorld) and
// the arena grid the simulator builds from it. One input holds the world
// YAML, its map YAML and the map image (fuzz_files.hpp), written as
// world.yaml, map.yaml and map.pgm; the seeds say "map: map.yaml" and
// "image: map.pgm". Contract checked:
//  - LoadWorld returns a world or throws WorldError; nothing else escapes;
//  - a world it returns has a map whose cells match its size, and the
//    queries khep-sim makes on it (ray casts and the body's overlap at the
//    start pose) return finite values in range.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_files.hpp"
#include "khep/world/grid.hpp"
#include "khep/world/world_io.hpp"

using khep::fuzz::Broken;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static khep::fuzz::TempDir dir;
  static const char* const kNames[] = {"world.yaml", "map.yaml", "map.pgm"};
  const std::vector<std::string_view> parts = khep::fuzz::SplitFiles(data, size, 3);
  for (size_t i = 0; i < 3; ++i) {
    if (i < parts.size())
      dir.Write(kNames[i], parts[i]);
    else
      dir.Remove(kNames[i]);
  }
  khep::world::World w;
  try {
    w = khep::world::LoadWorld(dir.path() + "/world.yaml");
  } catch (const khep::world::WorldError&) {
    return 0;
  }
  const khep::mapping::MapImage& m = w.map;
  if (m.width <= 0 || m.height <= 0 ||
      m.cells.size() != static_cast<size_t>(m.width) * static_cast<size_t>(m.height))
    Broken("world map size and cells disagree");
  const khep::world::Grid g(m);
  if (g.BlockedAt(w.start.x_m, w.start.y_m)) Broken("start accepted inside a wall");
  const double max_m = w.ir.max_range_m;
  for (int k = 0; k < 8; ++k) {
    const double d = g.Cast(w.start.x_m, w.start.y_m, w.start.theta_rad + k * M_PI / 4, max_m);
    if (!(d >= 0 && d <= max_m)) Broken("ray cast outside [0, max_range]");
  }
  const khep::world::Contact c = g.DiscContact(w.start.x_m, w.start.y_m, w.robot.body_radius_m);
  if (!std::isfinite(c.penetration_m) || c.penetration_m < 0) Broken("contact not finite");
  for (const khep::world::Lamp& l : w.food) {
    if (g.BlockedAt(l.x_m, l.y_m)) Broken("lamp accepted inside a wall");
  }
  (void)khep::world::CheckRobotPlace(w, w.nest.x_m, w.nest.y_m);
  return 0;
}
