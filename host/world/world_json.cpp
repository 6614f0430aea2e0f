#include "khep/world/world_json.hpp"

#include <cstdio>

namespace khep::world {
namespace {

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string Str(const std::string& s) {
  std::string o = "\"";
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      o += buf;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

}  // namespace

void WriteMapJson(std::ostream& out, const mapping::MapImage& m, const std::string& path) {
  out << "{\"path\": " << Str(path) << ", \"width\": " << m.width << ", \"height\": " << m.height
      << ", \"resolution_m\": " << Num(m.resolution_m) << ", \"origin\": [" << Num(m.origin_x_m)
      << ", " << Num(m.origin_y_m) << ", " << Num(m.origin_yaw_rad) << "], \"cells_hex\": \"";
  static const char kHex[] = "0123456789abcdef";
  std::string hex(2 * m.cells.size(), '0');
  for (size_t i = 0; i < m.cells.size(); i++) {
    hex[2 * i] = kHex[m.cells[i] >> 4];
    hex[2 * i + 1] = kHex[m.cells[i] & 0xf];
  }
  out << hex << "\"}";
}

void WriteWorldJson(std::ostream& out, const World& w) {
  out << "{\"name\": " << Str(w.name) << ", \"path\": " << Str(w.path)
      << ", \"map_path\": " << Str(w.map_path) << ",\n \"start\": {\"x_m\": " << Num(w.start.x_m)
      << ", \"y_m\": " << Num(w.start.y_m) << ", \"theta_rad\": " << Num(w.start.theta_rad)
      << "},\n \"nest\": {\"x_m\": " << Num(w.nest.x_m) << ", \"y_m\": " << Num(w.nest.y_m)
      << ", \"radius_m\": " << Num(w.nest.radius_m) << "},\n \"food\": [";
  for (size_t i = 0; i < w.food.size(); i++) {
    const Lamp& l = w.food[i];
    out << (i ? ", " : "") << "{\"x_m\": " << Num(l.x_m) << ", \"y_m\": " << Num(l.y_m)
        << ", \"intensity\": " << Num(l.intensity) << ", \"reach_m\": " << Num(l.reach_radius_m)
        << "}";
  }
  out << "],\n \"robot\": {\"radius_m\": " << Num(w.robot.body_radius_m)
      << ", \"wheel_base_m\": " << Num(w.robot.wheel_base_m) << ", \"name\": " << Str(w.robot_name)
      << ", \"file\": " << Str(w.robot_path)
      << ",\n   \"ir\": {\"cone_deg\": " << Num(w.ir.cone_rad / kDegToRad)
      << ", \"rays\": " << w.ir.rays << ", \"max_range_m\": " << Num(w.ir.max_range_m)
      << ", \"curve_floor\": " << w.ir.curve_floor << ", \"curve\": [";
  const auto& pts = w.ir.curve.points();
  for (size_t i = 0; i < pts.size(); i++)
    out << (i ? ", " : "") << "[" << Num(pts[i].distance_um / 1000.0) << ", " << pts[i].raw << "]";
  out << "], \"gain_sigma\": " << Num(w.ir.gain_sigma)
      << ", \"floor_mean\": " << Num(w.ir.floor_mean)
      << ", \"floor_sigma\": " << Num(w.ir.floor_sigma)
      << ", \"mult_noise\": " << Num(w.ir.mult_noise)
      << "},\n   \"slip\": {\"wheel_base_sigma\": " << Num(w.slip.wheel_base_sigma)
      << ", \"wheel_scale_sigma\": " << Num(w.slip.wheel_scale_sigma)
      << ", \"noise_m_per_sqrt_m\": " << Num(w.slip.noise_m_per_sqrt_m) << "}},\n \"map\": ";
  WriteMapJson(out, w.map, w.map_path);
  out << "}\n";
}

}  // namespace khep::world
