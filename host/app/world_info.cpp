#include "khep/app/world_info.hpp"

#include "khep/app/khepd_config.hpp"
#include "khep/world/world_io.hpp"

namespace khep::app {

WorldInfo LoadWorldInfo(const std::string& path) {
  world::World w;
  try {
    w = world::LoadWorld(path);
  } catch (const world::WorldError& e) {
    throw ConfigError(e.what());
  }
  WorldInfo info;
  info.path = w.path;
  info.name = w.name;
  info.map_path = w.map_path;
  info.map = std::move(w.map);
  info.has_map = info.map.width > 0 && info.map.height > 0;
  info.start_x_m = w.start.x_m;
  info.start_y_m = w.start.y_m;
  info.start_theta_rad = w.start.theta_rad;
  info.nest_x_m = w.nest.x_m;
  info.nest_y_m = w.nest.y_m;
  info.nest_radius_m = w.nest.radius_m;
  for (const world::Lamp& l : w.food) info.food.push_back({l.x_m, l.y_m});
  return info;
}

}  // namespace khep::app
