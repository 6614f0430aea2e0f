#include "khep/app/explore_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <optional>
#include <set>
#include <sstream>

#include "khep/app/yaml_fields.hpp"

namespace khep::app {

using yaml_fields::Fail;
using yaml_fields::Number;
using yaml_fields::Show;

void ApplyExplore(const YAML::Node& n, const std::string& file, ExploreConfig* e) {
  const std::set<std::string> allowed = {
      "walls_first",    "follow_new_walls", "wall_follow_max_mm",  "revisit_end_mm",
      "cruise_mm_s",    "cell_mm",          "unknown_cost",        "replan_period_ms",
      "leg_timeout_ms", "max_time_s",       "loop_close_above_mm", "loop_close_below_mm",
      "loop_follow_mm", "anchor_spacing_mm"};
  if (!n.IsMap()) Fail(file, "explore", "expected a mapping, got " + Show(n));
  for (const auto& kv : n) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(file, "explore." + k, "unknown key (expected one of: " + list + ")");
    }
  }
  control::ExplorerParams& p = e->params;
  auto flag = [&](const char* key, bool* out) {
    if (!n[key]) return;
    const std::string v = n[key].IsScalar() ? n[key].Scalar() : "";
    if (v != "true" && v != "false")
      Fail(file, std::string("explore.") + key, "expected true or false, got " + Show(n[key]));
    *out = v == "true";
  };
  auto number = [&](const char* key, double lo, double hi) -> std::optional<double> {
    if (!n[key]) return std::nullopt;
    return Number(file, n[key], std::string("explore.") + key, lo, hi);
  };
  auto whole = [&](const char* key, double lo, double hi) -> std::optional<double> {
    const std::optional<double> v = number(key, lo, hi);
    if (v && *v != std::floor(*v))
      Fail(file, std::string("explore.") + key, "expected a whole number, got " + Show(n[key]));
    return v;
  };
  flag("walls_first", &p.follow_walls_first);
  flag("follow_new_walls", &p.follow_new_walls);
  if (auto v = number("wall_follow_max_mm", 100, 1e6)) p.wall_follow_max_m = *v * 1e-3;
  if (auto v = number("revisit_end_mm", 10, 5000)) p.revisit_end_m = *v * 1e-3;
  if (auto v = number("cruise_mm_s", 10, 240)) p.follower.cruise_m_s = *v * 1e-3;
  if (auto v = whole("cell_mm", 1, 100)) p.cell_m = *v * 1e-3;
  if (auto v = whole("unknown_cost", 0, 253)) p.unknown_cost = static_cast<uint8_t>(*v);
  if (auto v = whole("replan_period_ms", 100, 60000))
    p.replan_period_ms = static_cast<uint32_t>(*v);
  if (auto v = whole("leg_timeout_ms", 1000, 600000)) p.leg_timeout_ms = static_cast<uint32_t>(*v);
  if (auto v = whole("max_time_s", 0, 86400)) p.max_time_ms = static_cast<uint32_t>(*v * 1000);
  if (auto v = number("loop_close_above_mm", 1, 10000)) p.loop_close_above_mm = *v;
  if (auto v = number("loop_close_below_mm", 0, 10000)) p.loop_close_below_mm = *v;
  if (p.loop_close_below_mm >= p.loop_close_above_mm) {
    std::ostringstream above;
    above << p.loop_close_above_mm;
    Fail(file, "explore.loop_close_below_mm",
         "must be below loop_close_above_mm (" + above.str() + " mm)");
  }
  if (auto v = number("loop_follow_mm", 10, 100000)) p.loop_follow_m = *v * 1e-3;
  if (auto v = number("anchor_spacing_mm", 10, 10000)) p.anchor_spacing_m = *v * 1e-3;
}

std::string ExploreYaml(const ExploreConfig& e) {
  const control::ExplorerParams& p = e.params;
  std::ostringstream o;
  auto mm = [](double m) { return static_cast<long>(std::lround(m * 1e3)); };
  o << "explore:\n";
  o << "  walls_first: " << (p.follow_walls_first ? "true" : "false") << "\n";
  o << "  follow_new_walls: " << (p.follow_new_walls ? "true" : "false") << "\n";
  o << "  wall_follow_max_mm: " << mm(p.wall_follow_max_m) << "\n";
  o << "  revisit_end_mm: " << mm(p.revisit_end_m) << "\n";
  o << "  cruise_mm_s: " << mm(p.follower.cruise_m_s) << "\n";
  o << "  cell_mm: " << mm(p.cell_m) << "\n";
  o << "  unknown_cost: " << static_cast<int>(p.unknown_cost) << "\n";
  o << "  replan_period_ms: " << p.replan_period_ms << "\n";
  o << "  leg_timeout_ms: " << p.leg_timeout_ms << "\n";
  o << "  max_time_s: " << p.max_time_ms / 1000 << "\n";
  o << "  loop_close_above_mm: " << p.loop_close_above_mm << "\n";
  o << "  loop_close_below_mm: " << p.loop_close_below_mm << "\n";
  o << "  loop_follow_mm: " << mm(p.loop_follow_m) << "\n";
  o << "  anchor_spacing_mm: " << mm(p.anchor_spacing_m) << "\n";
  return o.str();
}

}  // namespace khep::app
