#include "khep/app/khepd_config.hpp"

#include <dirent.h>
#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include "khep/app/yaml_fields.hpp"
#include "khep/io/serial_port.hpp"
#include "khep/robot.h"

#ifndef KHEP_SOURCE_DIR
#define KHEP_SOURCE_DIR "."
#endif

namespace khep::app {
namespace yaml_fields {

[[noreturn]] void Fail(const std::string& file, const std::string& field,
                       const std::string& problem) {
  throw ConfigError(file + ": field '" + field + "': " + problem);
}

std::string Show(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}

double Number(const std::string& file, const YAML::Node& n, const std::string& field, double lo,
              double hi) {
  double v = 0;
  bool ok = n.IsScalar();
  if (ok) {
    try {
      v = n.as<double>();
      ok = std::isfinite(v);
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok) {
    Fail(file, field, "expected a number, got " + Show(n));
  }
  if (v < lo || v > hi) {
    std::ostringstream s;
    s << "value " << n.Scalar() << " out of range [" << lo << ", " << hi << "]";
    Fail(file, field, s.str());
  }
  return v;
}

}  // namespace yaml_fields

namespace {

using yaml_fields::Fail;
using yaml_fields::Number;
using yaml_fields::Show;

void CheckKeys(const std::string& file, const YAML::Node& n, const std::string& field,
               const std::set<std::string>& allowed) {
  if (!n.IsMap()) {
    Fail(file, field.empty() ? "(top level)" : field, "expected a mapping, got " + Show(n));
  }
  for (const auto& kv : n) {
    // A key may be any node in YAML ("{[a]: 1}"); ours are all names.
    if (!kv.first.IsScalar()) {
      Fail(file, field.empty() ? "(top level)" : field,
           "expected key names, got " + Show(kv.first));
    }
    const std::string k = kv.first.Scalar();
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(file, field.empty() ? k : field + "." + k,
           "unknown key (expected one of: " + list + ")");
    }
  }
}

void Int(const std::string& file, const YAML::Node& parent, const std::string& section,
         const char* key, int* out, int lo, int hi) {
  if (!parent[key]) return;
  std::string field = section + "." + key;
  double v = Number(file, parent[key], field, lo, hi);
  if (v != std::floor(v)) {
    Fail(file, field, "expected a whole number, got " + Show(parent[key]));
  }
  *out = static_cast<int>(v);
}

YAML::Node ParseYaml(const std::string& text, const std::string& name) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(name + ": not valid YAML: " + e.what());
  }
}

YAML::Node LoadYamlFile(const std::string& path, const char* what) {
  // A directory opens but cannot be read: say so, not what the stream throws.
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    throw ConfigError(path + ": " +
                      (S_ISDIR(st.st_mode) ? "is a directory" : "not a regular file") + ", not a " +
                      what + " file");
  }
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open the " + std::string(what) + " file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": not valid YAML: " + e.what());
  }
}

void ApplyConfig(const YAML::Node& root, const std::string& file, Config* c) {
  if (root.IsNull()) return;  // an empty file is a valid, empty config
  CheckKeys(file, root, "",
            {"robot", "link", "drive", "status", "navigation", "planning", "ir_model", "lamp_model",
             "explore"});
  if (const YAML::Node m = root["explore"]) ApplyExplore(m, file, &c->explore);
  if (const YAML::Node m = root["ir_model"]) ApplyIrModel(m, file, &c->ir_model);
  if (const YAML::Node m = root["lamp_model"]) ApplyLampModel(m, file, &c->lamp_model);
  if (const YAML::Node r = root["robot"]) {
    CheckKeys(file, r, "robot", {"wheel_base_mm", "mm_per_pulse", "ir_geometry"});
    if (r["ir_geometry"]) {
      const std::string g = r["ir_geometry"].IsScalar() ? r["ir_geometry"].Scalar() : "";
      if (g == "webots") {
        c->ir_geometry = IrGeometry::kWebots;
      } else if (g == "player") {
        c->ir_geometry = IrGeometry::kPlayer;
      } else {
        Fail(file, "robot.ir_geometry", "expected webots or player, got " + Show(r["ir_geometry"]));
      }
    }
    if (r["wheel_base_mm"]) {
      double mm = Number(file, r["wheel_base_mm"], "robot.wheel_base_mm", 20, 200);
      c->wheel_base_um = static_cast<uint32_t>(std::lround(mm * 1000.0));
      c->robot_source = file;
    }
    if (r["mm_per_pulse"]) {
      double mm = Number(file, r["mm_per_pulse"], "robot.mm_per_pulse", 0.001, 0.131);
      c->pulse_nm = static_cast<uint32_t>(std::lround(mm * 1e6));
      c->robot_source = file;
    }
  }
  if (const YAML::Node l = root["link"]) {
    CheckKeys(file, l, "link",
              {"baud", "protocol", "heartbeat_ms", "ack_timeout_ms", "max_retries", "silence_ms",
               "reopen_max_ms", "telemetry_period_ms"});
    if (l["baud"]) {
      int baud = 0;
      Int(file, l, "link", "baud", &baud, 1, 10000000);
      if (!io::IsSupportedBaud(baud)) {
        Fail(
            file, "link.baud",
            std::to_string(baud) + " is not a Khepera II rate (9600, 19200, 38400, 57600, 115200)");
      }
      c->baud = baud;
    }
    if (l["protocol"]) {
      std::optional<link::Protocol> p =
          l["protocol"].IsScalar() ? link::ParseProtocol(l["protocol"].Scalar()) : std::nullopt;
      if (!p) {
        Fail(file, "link.protocol", "expected auto, binary or stock, got " + Show(l["protocol"]));
      }
      c->protocol = *p;
    }
    Int(file, l, "link", "heartbeat_ms", &c->heartbeat_ms, 20, 450);
    Int(file, l, "link", "ack_timeout_ms", &c->ack_timeout_ms, 5, 5000);
    Int(file, l, "link", "max_retries", &c->max_retries, 0, 20);
    Int(file, l, "link", "silence_ms", &c->silence_ms, 100, 60000);
    Int(file, l, "link", "reopen_max_ms", &c->reopen_max_ms, 10, 60000);
    Int(file, l, "link", "telemetry_period_ms", &c->telemetry_period_ms, 0, 1000);
    if (c->telemetry_period_ms % 10 != 0) {
      Fail(file, "link.telemetry_period_ms", "must be a multiple of 10");
    }
  }
  if (const YAML::Node d = root["drive"]) {
    CheckKeys(file, d, "drive", {"mode", "cruise", "turn", "ir_threshold", "command_period_ms"});
    if (d["mode"]) {
      std::optional<DriveMode> m =
          d["mode"].IsScalar() ? ParseDriveMode(d["mode"].Scalar()) : std::nullopt;
      if (!m)
        Fail(file, "drive.mode",
             "expected idle, wander, mission or explore, got " + Show(d["mode"]));
      c->drive_mode = *m;
      c->drive_mode_set = true;
    }
    Int(file, d, "drive", "cruise", &c->cruise, 0, 127);
    Int(file, d, "drive", "turn", &c->turn, 0, 127);
    Int(file, d, "drive", "ir_threshold", &c->ir_threshold, 1, 1023);
    Int(file, d, "drive", "command_period_ms", &c->command_period_ms, 10, 400);
  }
  if (const YAML::Node s = root["status"]) {
    CheckKeys(file, s, "status", {"every_s"});
    Int(file, s, "status", "every_s", &c->status_every_s, 1, 3600);
  }
  if (const YAML::Node n = root["navigation"]) {
    CheckKeys(file, n, "navigation",
              {"mode", "start", "world", "map", "map_stored", "filter_seed", "map_resolution_mm",
               "baseline_map_period_s", "slam_particles", "slam_map_time_s"});
    if (n["mode"]) {
      std::optional<NavMode> m =
          n["mode"].IsScalar() ? ParseNavMode(n["mode"].Scalar()) : std::nullopt;
      if (!m) {
        Fail(file, "navigation.mode",
             std::string("expected ") + NavModeChoices() + ", got " + Show(n["mode"]));
      }
      c->nav_mode = *m;
      c->nav_mode_set = true;
    }
    if (n["start"]) {
      std::optional<StartKind> k =
          n["start"].IsScalar() ? ParseStartKind(n["start"].Scalar()) : std::nullopt;
      if (!k) Fail(file, "navigation.start", "expected known or unknown, got " + Show(n["start"]));
      c->start = *k;
    }
    if (n["world"]) {
      if (!n["world"].IsScalar()) Fail(file, "navigation.world", "expected a file name");
      c->world_path = n["world"].Scalar();
    }
    if (n["map"]) {
      if (!n["map"].IsScalar() || n["map"].Scalar().empty())
        Fail(file, "navigation.map", "expected a map_server YAML file name");
      c->map_path = n["map"].Scalar();
      // A map named anew is read from its file; only the log's copy holds both.
      c->map_stored.clear();
    }
    if (n["map_stored"]) {
      if (!n["map_stored"].IsScalar() || !n["map"])
        Fail(file, "navigation.map_stored", "expected khepd's text of the map, beside map");
      c->map_stored = n["map_stored"].Scalar();
    }
    if (n["filter_seed"]) {
      double v = Number(file, n["filter_seed"], "navigation.filter_seed", 0, 4294967295.0);
      if (v != std::floor(v)) Fail(file, "navigation.filter_seed", "expected a whole number");
      c->filter_seed = static_cast<uint64_t>(v);
    }
    Int(file, n, "navigation", "map_resolution_mm", &c->map_resolution_mm, 1, 100);
    Int(file, n, "navigation", "slam_particles", &c->slam_particles, 1, 4096);
    Int(file, n, "navigation", "slam_map_time_s", &c->slam_map_time_s, 1, kMaxSlamMapTimeS);
    Int(file, n, "navigation", "baseline_map_period_s", &c->baseline_map_period_s, 1, 3600);
  }
  if (const YAML::Node p = root["planning"]) {
    CheckKeys(file, p, "planning", {"coastal", "coastal_budget_mm", "coastal_nest_budget_mm"});
    if (p["coastal"]) {
      const std::string v = p["coastal"].IsScalar() ? p["coastal"].Scalar() : "";
      if (v != "true" && v != "false")
        Fail(file, "planning.coastal", "expected true or false, got " + Show(p["coastal"]));
      c->coastal = v == "true";
    }
    Int(file, p, "planning", "coastal_budget_mm", &c->coastal_budget_mm, 5, 1000);
    Int(file, p, "planning", "coastal_nest_budget_mm", &c->coastal_nest_budget_mm, 5, 1000);
  }
}

// A string as a double-quoted YAML scalar (paths may hold ':' or '#', and
// any byte but NUL): control characters are escaped, since a raw line
// break inside the quotes reads back as a space.
std::string YamlQuoted(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += ch;
    } else if (u < 0x20 || u == 0x7f) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\x%02x", u);
      o += esc;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

bool IsFile(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::vector<std::string> ListWorlds(const std::string& dir) {
  std::vector<std::string> out;
  if (DIR* d = opendir(dir.c_str())) {
    while (struct dirent* e = readdir(d)) {
      std::string n = e->d_name;
      if (n.size() > 5 && n.compare(n.size() - 5, 5, ".yaml") == 0) {
        out.push_back(n.substr(0, n.size() - 5));
      }
    }
    closedir(d);
  }
  return out;
}

}  // namespace

std::optional<NavMode> ParseNavMode(const std::string& s) {
  if (s == "dead-reckoning") return NavMode::kDeadReckoning;
  if (s == "map-only") return NavMode::kMapOnly;
  if (s == "localise") return NavMode::kLocalise;
  if (s == "baseline-2016") return NavMode::kBaseline2016;
  if (s == "slam") return NavMode::kSlam;
  return std::nullopt;
}

const char* NavModeChoices() { return "dead-reckoning, map-only, localise, baseline-2016 or slam"; }

const char* NavModeName(NavMode m) {
  switch (m) {
    case NavMode::kDeadReckoning:
      return "dead-reckoning";
    case NavMode::kMapOnly:
      return "map-only";
    case NavMode::kLocalise:
      return "localise";
    case NavMode::kBaseline2016:
      return "baseline-2016";
    case NavMode::kSlam:
      return "slam";
  }
  return "?";
}

std::optional<StartKind> ParseStartKind(const std::string& s) {
  if (s == "known") return StartKind::kKnown;
  if (s == "unknown") return StartKind::kUnknown;
  return std::nullopt;
}

const char* StartKindName(StartKind s) { return s == StartKind::kKnown ? "known" : "unknown"; }

std::optional<DriveMode> ParseDriveMode(const std::string& s) {
  if (s == "idle") return DriveMode::kIdle;
  if (s == "wander") return DriveMode::kWander;
  if (s == "mission") return DriveMode::kMission;
  if (s == "calibrate") return DriveMode::kCalibrate;
  if (s == "explore") return DriveMode::kExplore;
  return std::nullopt;
}

const char* DriveModeName(DriveMode m) {
  switch (m) {
    case DriveMode::kIdle:
      return "idle";
    case DriveMode::kWander:
      return "wander";
    case DriveMode::kMission:
      return "mission";
    case DriveMode::kCalibrate:
      return "calibrate";
    case DriveMode::kExplore:
      return "explore";
  }
  return "?";
}

std::string Config::ToYaml() const {
  std::ostringstream o;
  char buf[64];
  o << "robot:\n";
  std::snprintf(buf, sizeof(buf), "%.3f", wheel_base_um / 1000.0);
  o << "  wheel_base_mm: " << buf << "\n";
  std::snprintf(buf, sizeof(buf), "%.6f", pulse_nm / 1e6);
  o << "  mm_per_pulse: " << buf << "\n";
  o << "  ir_geometry: " << (ir_geometry == IrGeometry::kWebots ? "webots" : "player") << "\n";
  o << "link:\n";
  o << "  baud: " << baud << "\n";
  o << "  protocol: " << link::ProtocolName(protocol) << "\n";
  o << "  heartbeat_ms: " << heartbeat_ms << "\n";
  o << "  ack_timeout_ms: " << ack_timeout_ms << "\n";
  o << "  max_retries: " << max_retries << "\n";
  o << "  silence_ms: " << silence_ms << "\n";
  o << "  reopen_max_ms: " << reopen_max_ms << "\n";
  o << "  telemetry_period_ms: " << telemetry_period_ms << "\n";
  o << "drive:\n";
  o << "  mode: " << DriveModeName(drive_mode) << "\n";
  o << "  cruise: " << cruise << "\n";
  o << "  turn: " << turn << "\n";
  o << "  ir_threshold: " << ir_threshold << "\n";
  o << "  command_period_ms: " << command_period_ms << "\n";
  o << "status:\n";
  o << "  every_s: " << status_every_s << "\n";
  o << "navigation:\n";
  o << "  mode: " << NavModeName(nav_mode) << "\n";
  o << "  start: " << StartKindName(start) << "\n";
  if (!world_path.empty()) o << "  world: " << YamlQuoted(world_path) << "\n";
  if (!map_path.empty()) {
    o << "  map: " << YamlQuoted(map_path) << "\n";
    if (!map_stored.empty()) o << "  map_stored: " << YamlQuoted(map_stored) << "\n";
  }
  o << "  filter_seed: " << filter_seed << "\n";
  o << "  map_resolution_mm: " << map_resolution_mm << "\n";
  o << "  baseline_map_period_s: " << baseline_map_period_s << "\n";
  o << "  slam_particles: " << slam_particles << "\n";
  o << "  slam_map_time_s: " << slam_map_time_s << "\n";
  o << "planning:\n";
  o << "  coastal: " << (coastal ? "true" : "false") << "\n";
  o << "  coastal_budget_mm: " << coastal_budget_mm << "\n";
  o << "  coastal_nest_budget_mm: " << coastal_nest_budget_mm << "\n";
  o << IrModelYaml(ir_model);
  o << LampModelYaml(lamp_model);
  o << ExploreYaml(explore);
  return o.str();
}

void LoadConfigFile(const std::string& path, Config* c) {
  ApplyConfig(LoadYamlFile(path, "config"), path, c);
}

void LoadConfigText(const std::string& text, const std::string& name, Config* c) {
  ApplyConfig(ParseYaml(text, name), name, c);
}

void ResolveDefaults(Config* c) {
  if (c->wheel_base_um == 0) c->wheel_base_um = KHEP_WHEEL_BASE_UM;
  if (c->pulse_nm == 0) c->pulse_nm = KHEP_PULSE_NM;
}

std::string ResolveWorld(const std::string& w) {
  if (IsFile(w)) return w;
  std::vector<std::string> dirs = {"tools/sim/worlds",
                                   std::string(KHEP_SOURCE_DIR) + "/tools/sim/worlds"};
  for (const std::string& d : dirs) {
    std::string p = d + "/" + w + ".yaml";
    if (IsFile(p)) return p;
  }
  struct stat st;
  if (::stat(w.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw ConfigError("world '" + w + "': is a directory, not a world file (and no " + w +
                      ".yaml in " + dirs[1] + ")");
  std::string known;
  for (const std::string& n : ListWorlds(dirs[1])) {
    known += (known.empty() ? "" : ", ") + n;
  }
  throw ConfigError("world '" + w + "': no such file, and no " + w + ".yaml in " + dirs[1] +
                    " (worlds there: " + (known.empty() ? "none" : known) + ")");
}

uint64_t ParseDurationMs(const std::string& s, const std::string& what) {
  const char* begin = s.c_str();
  char* end = nullptr;
  double v = std::strtod(begin, &end);
  const std::string u = end && end != begin ? std::string(end) : std::string("?");
  double scale = 0;
  if (u.empty() || u == "s")
    scale = 1000;
  else if (u == "ms")
    scale = 1;
  else if (u == "m" || u == "min")
    scale = 60000;
  else if (u == "h")
    scale = 3600000;
  if (scale == 0 || std::isspace(static_cast<unsigned char>(s[0])) || !(v > 0) ||
      !std::isfinite(v) || v * scale > 1e12) {
    throw ConfigError(what + ": '" + s + "' is not a duration (examples: 60s, 500ms, 2m, 1h)");
  }
  return static_cast<uint64_t>(std::llround(v * scale));
}

int ParseMapTimeS(const std::string& s, const std::string& what) {
  const char* begin = s.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  const std::string u = end && end != begin ? std::string(end) : std::string("?");
  double scale_s = 0;
  if (u == "s")
    scale_s = 1;
  else if (u == "m" || u == "min")
    scale_s = 60;
  else if (u == "h")
    scale_s = 3600;
  const double t_s = v * scale_s;
  if (scale_s == 0 || std::isspace(static_cast<unsigned char>(s[0])) || !std::isfinite(v) ||
      !(t_s >= 1) || t_s > kMaxSlamMapTimeS || t_s != std::floor(t_s)) {
    throw ConfigError(what + ": '" + s +
                      "' is not a mapping time: robot time in whole seconds with its unit, s, m "
                      "or h, from 1s to " +
                      std::to_string(kMaxSlamMapTimeS / 3600) + "h (examples: 300s, 5m, 1h)");
  }
  return static_cast<int>(t_s);
}

}  // namespace khep::app
