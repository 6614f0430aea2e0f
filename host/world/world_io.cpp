#include "khep/world/world_io.hpp"

#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <set>
#include <sstream>
#include <vector>

#include "khep/world/grid.hpp"

namespace khep::world {
namespace {

class Ctx {
 public:
  explicit Ctx(std::string file) : file_(std::move(file)) {}
  // An empty field is the document itself: "(top level)".
  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw WorldError(file_ + ": " + (field.empty() ? "(top level)" : "field '" + field + "'") +
                     ": " + problem);
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

std::string Show(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}

void CheckKeys(const Ctx& c, const YAML::Node& n, const std::string& field,
               const std::set<std::string>& allowed) {
  if (!n.IsMap()) c.Fail(field, "expected a mapping, got " + Show(n));
  for (const auto& kv : n) {
    // A key may be any node in YAML ("{[a]: 1}"); ours are all names.
    if (!kv.first.IsScalar())
      c.Fail(field.empty() ? "(top level)" : field, "expected key names, got " + Show(kv.first));
    const std::string k = kv.first.Scalar();
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      c.Fail(field.empty() ? k : field + "." + k, "unknown key (expected one of: " + list + ")");
    }
  }
}

// " (UNIT)" for a message, or nothing for a plain number.
std::string InUnit(const char* unit) { return *unit ? std::string(" (") + unit + ")" : ""; }

double Number(const Ctx& c, const YAML::Node& n, const std::string& field, const char* unit) {
  if (!n.IsScalar()) c.Fail(field, "expected a number" + InUnit(unit) + ", got " + Show(n));
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v))
      c.Fail(field, "expected a finite number" + InUnit(unit) + ", got " + Show(n));
    return v;
  } catch (const YAML::Exception&) {
    c.Fail(field, "expected a number" + InUnit(unit) + ", got " + Show(n));
  }
}

// Required number n[key], in unit.
double Req(const Ctx& c, const YAML::Node& n, const std::string& parent, const std::string& key,
           const char* unit) {
  const std::string f = parent.empty() ? key : parent + "." + key;
  if (!n[key]) c.Fail(f, "missing: expected a number" + InUnit(unit));
  return Number(c, n[key], f, unit);
}

// Optional number in unit: updates *v when present; checks lo <= v <= hi.
void Opt(const Ctx& c, const YAML::Node& n, const std::string& parent, const std::string& key,
         double* v, double lo, double hi, const char* unit) {
  if (!n[key]) return;
  const std::string f = parent + "." + key;
  const double x = Number(c, n[key], f, unit);
  if (x < lo || x > hi) {
    const std::string u = *unit ? std::string(" ") + unit : "";
    std::ostringstream s;
    s << "value " << x << u << " out of range [" << lo << ", " << hi << "]" << u;
    c.Fail(f, s.str());
  }
  *v = x;
}

void OptOpt(const Ctx& c, const YAML::Node& n, const std::string& parent, const std::string& key,
            std::optional<double>* v, double lo, double hi, const char* unit) {
  if (!n[key]) return;
  double x = 0;
  Opt(c, n, parent, key, &x, lo, hi, unit);
  *v = x;
}

// The IR curve's raw values may exceed the 10-bit ADC (a contact value the
// readings clip from), within reason.
constexpr double kMaxCurveRaw = 2000;

// ir.curve: [[distance_mm, raw], ...], distances increasing, raw values
// decreasing, as mapping::IrResponse requires.
std::vector<mapping::IrCurvePoint> IrCurve(const Ctx& c, const YAML::Node& n) {
  if (!n.IsSequence())
    c.Fail("ir.curve", "expected a list of [distance_mm, raw] pairs, got " + Show(n));
  if (n.size() < 2)
    c.Fail("ir.curve",
           "expected at least 2 [distance_mm, raw] pairs, got " + std::to_string(n.size()));
  std::vector<mapping::IrCurvePoint> pts;
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string f = "ir.curve[" + std::to_string(i) + "]";
    if (!n[i].IsSequence() || n[i].size() != 2) c.Fail(f, "expected [distance_mm, raw]");
    const double d_mm = Number(c, n[i][0], f, "mm");
    const double raw = Number(c, n[i][1], f, "raw ADC counts");
    if (d_mm < 0 || d_mm > 1000) {
      std::ostringstream s;
      s << "distance " << d_mm << " mm out of range [0, 1000]";
      c.Fail(f, s.str());
    }
    if (raw < 0 || raw > kMaxCurveRaw || raw != std::floor(raw)) {
      std::ostringstream s;
      s << "raw " << raw << ": expected an integer in [0, " << kMaxCurveRaw << "] (ADC counts)";
      c.Fail(f, s.str());
    }
    const mapping::IrCurvePoint p{static_cast<int32_t>(std::lround(d_mm * 1000)),
                                  static_cast<int32_t>(raw)};
    if (!pts.empty() && p.distance_um <= pts.back().distance_um)
      c.Fail(f, "distances must increase along the curve");
    if (!pts.empty() && p.raw >= pts.back().raw)
      c.Fail(f, "raw values must decrease along the curve");
    pts.push_back(p);
  }
  return pts;
}

// Why path cannot be read as a file ("" when it can be tried): missing, a
// directory or something else not a regular file, or not readable.
std::string NotAFile(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return std::strerror(errno);
  if (S_ISDIR(st.st_mode)) return "is a directory, not a file";
  // A pipe or a device could be endless: only regular files are read.
  if (!S_ISREG(st.st_mode)) return "not a regular file";
  if (::access(path.c_str(), R_OK) != 0) return std::strerror(errno);
  return "";
}

std::string DirOf(const std::string& path) {
  const size_t s = path.find_last_of('/');
  return s == std::string::npos ? "" : path.substr(0, s + 1);
}

std::string StemOf(const std::string& path) {
  const size_t s = path.find_last_of('/');
  std::string f = s == std::string::npos ? path : path.substr(s + 1);
  const size_t d = f.find_last_of('.');
  return d == std::string::npos ? f : f.substr(0, d);
}

// The simulated robot's keys (robot, noise, ir, ambient) of a world or a
// robot file into w; a robot file's noise has no seed (the run's is the
// world's or --seed's).
void ReadSimulatedRobot(const Ctx& c, const YAML::Node& root, World* wp, bool seed_allowed) {
  World& w = *wp;
  if (root["robot"]) {
    const YAML::Node r = root["robot"];
    CheckKeys(c, r, "robot", {"wheel_base", "mm_per_pulse", "radius", "speed_tau"});
    Opt(c, r, "robot", "wheel_base", &w.robot.wheel_base_m, 0.03, 0.10, "m");
    double mm = w.robot.pulse_m * 1000;
    Opt(c, r, "robot", "mm_per_pulse", &mm, 0.01, 1.0, "mm");
    w.robot.pulse_m = mm / 1000;
    Opt(c, r, "robot", "radius", &w.robot.body_radius_m, 0.01, 0.2, "m");
    Opt(c, r, "robot", "speed_tau", &w.robot.speed_tau_s, 0.0, 1.0, "s");
  }

  if (root["noise"]) {
    const YAML::Node n = root["noise"];
    if (!seed_allowed && n.IsMap() && n["seed"])
      c.Fail("noise.seed",
             "a robot file has no seed (the run's seed is the world's noise.seed or --seed)");
    CheckKeys(
        c, n, "noise",
        {"seed", "wheel_base_sigma", "wheel_scale_sigma", "wheel_base_error", "left_scale_error",
         "right_scale_error", "slip", "ir_gain_sigma", "ir_floor_mean", "ir_floor_sigma", "ir_mult",
         "ir_floor_noise", "ambient_mult", "ambient_add", "ir_gains", "ir_floors"});
    if (n["seed"]) {
      try {
        w.seed = n["seed"].as<uint64_t>();
      } catch (const YAML::Exception&) {
        c.Fail("noise.seed", "expected a non-negative integer, got " + Show(n["seed"]));
      }
    }
    SlipParams& s = w.slip;
    Opt(c, n, "noise", "wheel_base_sigma", &s.wheel_base_sigma, 0, 0.2, "fraction");
    Opt(c, n, "noise", "wheel_scale_sigma", &s.wheel_scale_sigma, 0, 0.2, "fraction");
    OptOpt(c, n, "noise", "wheel_base_error", &s.wheel_base_error, -0.5, 0.5, "fraction");
    OptOpt(c, n, "noise", "left_scale_error", &s.left_scale_error, -0.5, 0.5, "fraction");
    OptOpt(c, n, "noise", "right_scale_error", &s.right_scale_error, -0.5, 0.5, "fraction");
    Opt(c, n, "noise", "slip", &s.noise_m_per_sqrt_m, 0, 0.1, "m per sqrt(m)");
    Opt(c, n, "noise", "ir_gain_sigma", &w.ir.gain_sigma, 0, 1, "fraction");
    Opt(c, n, "noise", "ir_floor_mean", &w.ir.floor_mean, 0, 1023, "raw ADC counts");
    Opt(c, n, "noise", "ir_floor_sigma", &w.ir.floor_sigma, 0, 500, "raw ADC counts");
    Opt(c, n, "noise", "ir_mult", &w.ir.mult_noise, 0, 1, "fraction");
    Opt(c, n, "noise", "ir_floor_noise", &w.ir.floor_noise, 0, 200, "raw ADC counts");
    Opt(c, n, "noise", "ambient_mult", &w.ambient.mult_noise, 0, 1, "fraction");
    Opt(c, n, "noise", "ambient_add", &w.ambient.add_noise, 0, 200, "raw ADC counts");
    // Per-sensor values fixed instead of drawn (IrParams::fixed_gain).
    auto eight = [&](const char* key, double lo, double hi, const char* unit,
                     std::optional<std::array<double, kIrCount>>* out) {
      if (!n[key]) return;
      const std::string f = std::string("noise.") + key;
      const YAML::Node l = n[key];
      if (!l.IsSequence() || l.size() != kIrCount)
        c.Fail(f, "expected a list of 8 values, sensors 0..7, got " + Show(l));
      std::array<double, kIrCount> v{};
      for (int k = 0; k < kIrCount; ++k) {
        const std::string fk = f + "[" + std::to_string(k) + "]";
        v[k] = Number(c, l[k], fk, unit);
        if (v[k] < lo || v[k] > hi) {
          std::ostringstream m;
          m << "value " << v[k] << " " << unit << " out of range [" << lo << ", " << hi << "] "
            << unit;
          c.Fail(fk, m.str());
        }
      }
      *out = v;
    };
    eight("ir_gains", 0.25, 4, "x", &w.ir.fixed_gain);
    eight("ir_floors", 0, 400, "raw ADC counts", &w.ir.fixed_floor);
  }

  if (root["ir"]) {
    const YAML::Node n = root["ir"];
    CheckKeys(c, n, "ir",
              {"cone_deg", "rays", "max_range", "saturation", "poses", "curve", "curve_floor"});
    double cone = w.ir.cone_rad / kDegToRad;
    Opt(c, n, "ir", "cone_deg", &cone, 0, 180, "deg");
    w.ir.cone_rad = cone * kDegToRad;
    double rays = w.ir.rays;
    Opt(c, n, "ir", "rays", &rays, 1, 64, "rays");
    if (rays != std::floor(rays)) c.Fail("ir.rays", "expected an integer");
    w.ir.rays = static_cast<int>(rays);
    Opt(c, n, "ir", "max_range", &w.ir.max_range_m, 0.01, 1.0, "m");
    double sat = w.ir.saturation;
    Opt(c, n, "ir", "saturation", &sat, 1, 1023, "raw ADC counts");
    w.ir.saturation = static_cast<int>(sat);
    if (n["poses"]) {
      const YAML::Node p = n["poses"];
      if (!p.IsSequence() || p.size() != kIrCount)
        c.Fail("ir.poses", "expected a list of 8 [x_mm, y_mm, deg] entries");
      for (int k = 0; k < kIrCount; ++k) {
        const std::string f = "ir.poses[" + std::to_string(k) + "]";
        if (!p[k].IsSequence() || p[k].size() != 3) c.Fail(f, "expected [x_mm, y_mm, deg]");
        w.ir.poses[k].x_m = Number(c, p[k][0], f, "mm") / 1000;
        w.ir.poses[k].y_m = Number(c, p[k][1], f, "mm") / 1000;
        w.ir.poses[k].theta_rad = Number(c, p[k][2], f, "deg") * kDegToRad;
      }
    }
    if (n["curve"]) w.ir.curve = mapping::IrResponse(IrCurve(c, n["curve"]));
    double floor = w.ir.curve_floor;
    Opt(c, n, "ir", "curve_floor", &floor, 0, kMaxCurveRaw, "raw ADC counts");
    if (floor != std::floor(floor)) c.Fail("ir.curve_floor", "expected an integer");
    w.ir.curve_floor = static_cast<int>(floor);
  }

  if (root["ambient"]) {
    const YAML::Node n = root["ambient"];
    CheckKeys(c, n, "ambient", {"dark_min", "dark_max", "bright", "occlusion"});
    Opt(c, n, "ambient", "dark_min", &w.ambient.dark_min, 0, 1023, "raw ADC counts");
    Opt(c, n, "ambient", "dark_max", &w.ambient.dark_max, 0, 1023, "raw ADC counts");
    Opt(c, n, "ambient", "bright", &w.ambient.bright, 0, 1023, "raw ADC counts");
    Opt(c, n, "ambient", "occlusion", &w.ambient.occlusion, 0, 1, "fraction");
    if (w.ambient.dark_max < w.ambient.dark_min) c.Fail("ambient.dark_max", "below dark_min");
  }
}

}  // namespace

std::string CheckRobotPlace(const World& w, double x_m, double y_m) {
  const Grid g(w.map);
  if (g.BlockedAt(x_m, y_m)) {
    std::ostringstream s;
    s << "(" << x_m << ", " << y_m << ") is inside a wall or outside the map";
    return s.str();
  }
  const Contact c = g.DiscContact(x_m, y_m, w.robot.body_radius_m);
  if (c.penetration_m > 0) {
    std::ostringstream s;
    s << "the robot (radius " << w.robot.body_radius_m << " m) at (" << x_m << ", " << y_m
      << ") overlaps a wall by " << c.penetration_m * 1000 << " mm";
    return s.str();
  }
  return "";
}

World LoadWorld(const std::string& path) {
  const Ctx c(path);
  if (const std::string bad = NotAFile(path); !bad.empty())
    throw WorldError(path + ": cannot open the world file: " + bad);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw WorldError(path + ": cannot open the world file");
  } catch (const YAML::Exception& e) {
    throw WorldError(path + ": not valid YAML: " + e.what());
  }
  CheckKeys(c, root, "",
            {"name", "map", "start", "nest", "food", "robot", "noise", "ir", "ambient"});
  World w;
  w.path = path;
  w.ir.poses = DefaultIrPoses();
  w.name = StemOf(path);
  if (root["name"]) {
    if (!root["name"].IsScalar()) c.Fail("name", "expected a string, got " + Show(root["name"]));
    w.name = root["name"].Scalar();
  }

  if (!root["map"]) c.Fail("map", "missing");
  if (!root["map"].IsScalar()) c.Fail("map", "expected a file name, got " + Show(root["map"]));
  const std::string m = root["map"].Scalar();
  if (m.empty()) c.Fail("map", "empty (expected a map_server YAML file name)");
  w.map_path = m[0] == '/' ? m : DirOf(path) + m;
  if (const std::string bad = NotAFile(w.map_path); !bad.empty())
    c.Fail("map", "cannot load the map " + w.map_path + ": " + bad);
  try {
    w.map = mapping::LoadMapYaml(w.map_path);
  } catch (const std::exception& e) {
    c.Fail("map", std::string("cannot load the map: ") + e.what());
  }

  // Robot first: the start check needs the body radius.
  ReadSimulatedRobot(c, root, &w, /*seed_allowed=*/true);

  if (!root["start"]) c.Fail("start", "missing");
  {
    const YAML::Node s = root["start"];
    CheckKeys(c, s, "start", {"x", "y", "theta"});
    w.start.x_m = Req(c, s, "start", "x", "m");
    w.start.y_m = Req(c, s, "start", "y", "m");
    w.start.theta_rad = Req(c, s, "start", "theta", "rad");
    const std::string bad = CheckRobotPlace(w, w.start.x_m, w.start.y_m);
    if (!bad.empty()) c.Fail("start", "start pose not free: " + bad);
  }

  if (!root["nest"]) c.Fail("nest", "missing");
  {
    const YAML::Node n = root["nest"];
    CheckKeys(c, n, "nest", {"x", "y", "radius"});
    w.nest.x_m = Req(c, n, "nest", "x", "m");
    w.nest.y_m = Req(c, n, "nest", "y", "m");
    Opt(c, n, "nest", "radius", &w.nest.radius_m, 0.01, 1.0, "m");
    if (Grid(w.map).BlockedAt(w.nest.x_m, w.nest.y_m))
      c.Fail("nest", "nest centre is inside a wall");
  }

  if (root["food"]) {
    const YAML::Node f = root["food"];
    if (!f.IsSequence()) c.Fail("food", "expected a list of lamps, got " + Show(f));
    const Grid g(w.map);
    for (size_t i = 0; i < f.size(); ++i) {
      const std::string fi = "food[" + std::to_string(i) + "]";
      CheckKeys(c, f[i], fi, {"x", "y", "intensity", "reach"});
      Lamp l;
      l.x_m = Req(c, f[i], fi, "x", "m");
      l.y_m = Req(c, f[i], fi, "y", "m");
      Opt(c, f[i], fi, "intensity", &l.intensity, 0.0, 100.0, "x the 50 W lamp");
      Opt(c, f[i], fi, "reach", &l.reach_radius_m, 0.0, 1.0, "m");
      if (g.BlockedAt(l.x_m, l.y_m)) c.Fail(fi, "lamp is inside a wall or outside the map");
      w.food.push_back(l);
    }
  }

  return w;
}

void LoadRobotFile(const std::string& path, World* w) {
  const Ctx c(path);
  if (const std::string bad = NotAFile(path); !bad.empty())
    throw WorldError(path + ": cannot open the robot file: " + bad);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw WorldError(path + ": cannot open the robot file");
  } catch (const YAML::Exception& e) {
    throw WorldError(path + ": not valid YAML: " + e.what());
  }
  // An empty file is the nominal robot, all defaults.
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  CheckKeys(c, root, "", {"name", "robot", "noise", "ir", "ambient"});
  World r;
  r.ir.poses = DefaultIrPoses();
  r.seed = w->seed;
  r.robot_name = StemOf(path);
  if (root["name"]) {
    if (!root["name"].IsScalar()) c.Fail("name", "expected a string, got " + Show(root["name"]));
    r.robot_name = root["name"].Scalar();
  }
  // The name goes into key=value event lines and file names: one word.
  if (r.robot_name.empty() || std::any_of(r.robot_name.begin(), r.robot_name.end(), [](char ch) {
        return static_cast<unsigned char>(ch) <= ' ' || ch == '=' || ch == '/';
      }))
    c.Fail("name", "expected one word (no spaces, '=' or '/'), got '" + r.robot_name + "'");
  ReadSimulatedRobot(c, root, &r, /*seed_allowed=*/false);
  World out = *w;
  out.robot = r.robot;
  out.slip = r.slip;
  out.ir = r.ir;
  out.ambient = r.ambient;
  out.robot_name = r.robot_name;
  out.robot_path = path;
  // The world's start was checked against its own robot's size.
  if (const std::string bad = CheckRobotPlace(out, out.start.x_m, out.start.y_m); !bad.empty())
    c.Fail("robot.radius",
           "the world " + w->path + "'s start pose does not fit this robot: " + bad);
  *w = std::move(out);
}

}  // namespace khep::world
