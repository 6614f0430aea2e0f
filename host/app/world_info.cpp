#include "khep/app/world_info.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "khep/app/khepd_config.hpp"
#include "khep/app/yaml_fields.hpp"

namespace khep::app {
namespace {

using yaml_fields::Fail;

// parent[key] as a number (any finite value); fallback when absent and not
// required.
double Num(const std::string& file, const YAML::Node& parent, const std::string& section,
           const char* key, bool required, double fallback) {
  const YAML::Node n = parent[key];
  const std::string field = section + "." + key;
  if (!n) {
    if (required) Fail(file, field, "missing");
    return fallback;
  }
  return yaml_fields::Number(file, n, field, -HUGE_VAL, HUGE_VAL);
}

std::string DirOf(const std::string& p) {
  size_t s = p.find_last_of('/');
  return s == std::string::npos ? std::string() : p.substr(0, s + 1);
}

std::string StemOf(const std::string& p) {
  size_t s = p.find_last_of('/');
  std::string f = s == std::string::npos ? p : p.substr(s + 1);
  size_t d = f.find_last_of('.');
  return d == std::string::npos ? f : f.substr(0, d);
}

}  // namespace

WorldInfo LoadWorldInfo(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open the world file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) Fail(path, "(top level)", "expected a mapping");
  WorldInfo w;
  w.path = path;
  w.name = StemOf(path);
  if (root["name"] && root["name"].IsScalar()) w.name = root["name"].Scalar();
  if (const YAML::Node m = root["map"]) {
    if (!m.IsScalar()) Fail(path, "map", "expected a file name");
    const std::string f = m.Scalar();
    w.map_path = (!f.empty() && f[0] == '/') ? f : DirOf(path) + f;
    try {
      w.map = mapping::LoadMapYaml(w.map_path);
    } catch (const mapping::MapError& e) {
      Fail(path, "map", std::string("cannot load the map: ") + e.what());
    }
    w.has_map = w.map.width > 0 && w.map.height > 0;
  }
  if (const YAML::Node s = root["start"]) {
    if (!s.IsMap()) Fail(path, "start", "expected a mapping {x, y, theta}");
    w.start_x_m = Num(path, s, "start", "x", true, 0);
    w.start_y_m = Num(path, s, "start", "y", true, 0);
    w.start_theta_rad = Num(path, s, "start", "theta", false, 0);
  }
  w.nest_x_m = w.start_x_m;
  w.nest_y_m = w.start_y_m;
  if (const YAML::Node n = root["nest"]) {
    if (!n.IsMap()) Fail(path, "nest", "expected a mapping {x, y, radius}");
    w.nest_x_m = Num(path, n, "nest", "x", true, 0);
    w.nest_y_m = Num(path, n, "nest", "y", true, 0);
    w.nest_radius_m = Num(path, n, "nest", "radius", false, 0.10);
    if (!(w.nest_radius_m > 0)) Fail(path, "nest.radius", "must be positive");
  }
  return w;
}

}  // namespace khep::app
