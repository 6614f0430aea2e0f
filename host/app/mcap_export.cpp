#include "khep/app/mcap_export.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "khep/app/json_writer.hpp"

namespace khep::app {
namespace {

// ---- JSON Schemas for the Foxglove message types used here, with the
// Foxglove field names; every nested type is written inline (no $ref), as
// the Foxglove schema files are.

std::string Prop(const std::string& name, const std::string& schema) {
  return JsonQuote(name) + ":" + schema;
}

std::string Obj(const std::string& title, const std::vector<std::string>& props) {
  std::string s = "{\"type\":\"object\"";
  if (!title.empty()) s += ",\"title\":" + JsonQuote(title);
  s += ",\"properties\":{";
  for (size_t i = 0; i < props.size(); i++) s += (i ? "," : "") + props[i];
  return s + "}}";
}

std::string Arr(const std::string& items) { return "{\"type\":\"array\",\"items\":" + items + "}"; }

const std::string kNum = "{\"type\":\"number\"}";
const std::string kInt = "{\"type\":\"integer\"}";
const std::string kStr = "{\"type\":\"string\"}";
const std::string kBool = "{\"type\":\"boolean\"}";

std::string TimeS() {
  return "{\"type\":\"object\",\"title\":\"time\",\"properties\":{\"sec\":{\"type\":\"integer\","
         "\"minimum\":0},\"nsec\":{\"type\":\"integer\",\"minimum\":0,\"maximum\":999999999}}}";
}
std::string DurationS() {
  return "{\"type\":\"object\",\"title\":\"duration\",\"properties\":{\"sec\":{\"type\":"
         "\"integer\"},\"nsec\":{\"type\":\"integer\",\"minimum\":0,\"maximum\":999999999}}}";
}
std::string Vec3S() {
  return Obj("foxglove.Vector3", {Prop("x", kNum), Prop("y", kNum), Prop("z", kNum)});
}
std::string Point3S() {
  return Obj("foxglove.Point3", {Prop("x", kNum), Prop("y", kNum), Prop("z", kNum)});
}
std::string QuatS() {
  return Obj("foxglove.Quaternion",
             {Prop("x", kNum), Prop("y", kNum), Prop("z", kNum), Prop("w", kNum)});
}
std::string PoseS() {
  return Obj("foxglove.Pose", {Prop("position", Vec3S()), Prop("orientation", QuatS())});
}
std::string ColorS() {
  return Obj("foxglove.Color",
             {Prop("r", kNum), Prop("g", kNum), Prop("b", kNum), Prop("a", kNum)});
}
std::string EnumS(const std::string& title, const std::vector<std::string>& names) {
  std::string s = "{\"title\":" + JsonQuote(title) + ",\"oneOf\":[";
  for (size_t i = 0; i < names.size(); i++) {
    s += (i ? "," : "") + std::string("{\"title\":") + JsonQuote(names[i]) +
         ",\"const\":" + std::to_string(i) + "}";
  }
  return s + "]}";
}

std::string GridSchema() {
  return Obj(
      "foxglove.Grid",
      {Prop("timestamp", TimeS()), Prop("frame_id", kStr), Prop("pose", PoseS()),
       Prop("column_count", kInt),
       Prop("cell_size", Obj("foxglove.Vector2", {Prop("x", kNum), Prop("y", kNum)})),
       Prop("row_stride", kInt), Prop("cell_stride", kInt),
       Prop("fields", Arr(Obj("foxglove.PackedElementField",
                              {Prop("name", kStr), Prop("offset", kInt),
                               Prop("type", EnumS("foxglove.NumericType",
                                                  {"UNKNOWN", "UINT8", "INT8", "UINT16", "INT16",
                                                   "UINT32", "INT32", "FLOAT32", "FLOAT64"}))}))),
       Prop("data", "{\"type\":\"string\",\"contentEncoding\":\"base64\"}")});
}

std::string PoseInFrameSchema() {
  return Obj("foxglove.PoseInFrame",
             {Prop("timestamp", TimeS()), Prop("frame_id", kStr), Prop("pose", PoseS())});
}

std::string FrameTransformSchema() {
  return Obj("foxglove.FrameTransform", {Prop("timestamp", TimeS()), Prop("parent_frame_id", kStr),
                                         Prop("child_frame_id", kStr), Prop("translation", Vec3S()),
                                         Prop("rotation", QuatS())});
}

std::string LogSchema() {
  return Obj("foxglove.Log",
             {Prop("timestamp", TimeS()),
              Prop("level", EnumS("foxglove.LogLevel",
                                  {"UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"})),
              Prop("message", kStr), Prop("name", kStr), Prop("file", kStr), Prop("line", kInt)});
}

std::string SceneUpdateSchema() {
  const std::string arrow =
      Obj("foxglove.ArrowPrimitive",
          {Prop("pose", PoseS()), Prop("shaft_length", kNum), Prop("shaft_diameter", kNum),
           Prop("head_length", kNum), Prop("head_diameter", kNum), Prop("color", ColorS())});
  const std::string cube =
      Obj("foxglove.CubePrimitive",
          {Prop("pose", PoseS()), Prop("size", Vec3S()), Prop("color", ColorS())});
  const std::string sphere =
      Obj("foxglove.SpherePrimitive",
          {Prop("pose", PoseS()), Prop("size", Vec3S()), Prop("color", ColorS())});
  const std::string cylinder =
      Obj("foxglove.CylinderPrimitive",
          {Prop("pose", PoseS()), Prop("size", Vec3S()), Prop("bottom_scale", kNum),
           Prop("top_scale", kNum), Prop("color", ColorS())});
  const std::string line =
      Obj("foxglove.LinePrimitive",
          {Prop("type", EnumS("foxglove.LineType", {"LINE_STRIP", "LINE_LOOP", "LINE_LIST"})),
           Prop("pose", PoseS()), Prop("thickness", kNum), Prop("scale_invariant", kBool),
           Prop("points", Arr(Point3S())), Prop("color", ColorS()), Prop("colors", Arr(ColorS())),
           Prop("indices", Arr(kInt))});
  const std::string triangles =
      Obj("foxglove.TriangleListPrimitive",
          {Prop("pose", PoseS()), Prop("points", Arr(Point3S())), Prop("color", ColorS()),
           Prop("colors", Arr(ColorS())), Prop("indices", Arr(kInt))});
  const std::string text =
      Obj("foxglove.TextPrimitive",
          {Prop("pose", PoseS()), Prop("billboard", kBool), Prop("font_size", kNum),
           Prop("scale_invariant", kBool), Prop("color", ColorS()), Prop("text", kStr)});
  const std::string model =
      Obj("foxglove.ModelPrimitive",
          {Prop("pose", PoseS()), Prop("scale", Vec3S()), Prop("color", ColorS()),
           Prop("override_color", kBool), Prop("url", kStr), Prop("media_type", kStr),
           Prop("data", "{\"type\":\"string\",\"contentEncoding\":\"base64\"}")});
  const std::string entity = Obj(
      "foxglove.SceneEntity",
      {Prop("timestamp", TimeS()), Prop("frame_id", kStr), Prop("id", kStr),
       Prop("lifetime", DurationS()), Prop("frame_locked", kBool),
       Prop("metadata",
            Arr(Obj("foxglove.KeyValuePair", {Prop("key", kStr), Prop("value", kStr)}))),
       Prop("arrows", Arr(arrow)), Prop("cubes", Arr(cube)), Prop("spheres", Arr(sphere)),
       Prop("cylinders", Arr(cylinder)), Prop("lines", Arr(line)),
       Prop("triangles", Arr(triangles)), Prop("texts", Arr(text)), Prop("models", Arr(model))});
  const std::string deletion =
      Obj("foxglove.SceneEntityDeletion",
          {Prop("timestamp", TimeS()),
           Prop("type", EnumS("foxglove.SceneEntityDeletionType", {"MATCHING_ID", "ALL"})),
           Prop("id", kStr)});
  return Obj("foxglove.SceneUpdate",
             {Prop("deletions", Arr(deletion)), Prop("entities", Arr(entity))});
}

// ---- Messages. Written by hand, compact (no spaces): a /particles
// message holds a thousand points, ten times a second.

struct Rgba {
  double r, g, b, a;
};

class Json {
 public:
  std::string s;
  void Raw(const char* t) { s += t; }
  void Raw(const std::string& t) { s += t; }
  void Key(const char* k) {
    s += '"';
    s += k;
    s += "\":";
  }
  // Metres and radians to 0.1 mm / 0.1 mrad by default: below what a
  // picture shows.
  void Num(double v, int digits = 4) {
    if (!std::isfinite(v)) v = 0;
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
    // "-0.0000" and trailing zeros say nothing.
    std::string t = buf;
    while (t.size() > 1 && t.back() == '0') t.pop_back();
    if (!t.empty() && t.back() == '.') t.pop_back();
    if (t == "-0") t = "0";
    s += t;
  }
  void Int(uint64_t v) { s += std::to_string(v); }
  void Str(const std::string& v) { s += JsonQuote(v); }
  void Time(uint64_t t_ns) {
    s += "{\"sec\":" + std::to_string(t_ns / 1000000000u) +
         ",\"nsec\":" + std::to_string(t_ns % 1000000000u) + "}";
  }
  void Vec(double x, double y, double z, int digits = 4) {
    Raw("{\"x\":");
    Num(x, digits);
    Raw(",\"y\":");
    Num(y, digits);
    Raw(",\"z\":");
    Num(z, digits);
    Raw("}");
  }
  void Quat(double yaw_rad) {
    Raw("{\"x\":0,\"y\":0,\"z\":");
    Num6(std::sin(yaw_rad / 2));
    Raw(",\"w\":");
    Num6(std::cos(yaw_rad / 2));
    Raw("}");
  }
  void Pose(double x, double y, double z, double yaw_rad) {
    Raw("{\"position\":");
    Vec(x, y, z);
    Raw(",\"orientation\":");
    Quat(yaw_rad);
    Raw("}");
  }
  void Color(const Rgba& c) {
    Raw("{\"r\":");
    Num(c.r);
    Raw(",\"g\":");
    Num(c.g);
    Raw(",\"b\":");
    Num(c.b);
    Raw(",\"a\":");
    Num(c.a);
    Raw("}");
  }

 private:
  void Num6(double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.6f", std::isfinite(v) ? v : 0.0);
    s += buf;
  }
};

const Rgba kEstimate{0.10, 0.45, 0.95, 1.0};
const Rgba kEllipse{0.10, 0.45, 0.95, 0.3};
const Rgba kTruth{0.10, 0.70, 0.20, 1.0};
const Rgba kPath{0.95, 0.55, 0.05, 1.0};
const Rgba kCorner{0.85, 0.25, 0.05, 1.0};
const Rgba kFrontier{0.65, 0.25, 0.85, 0.6};
const Rgba kBeamSeen{0.05, 0.80, 0.30, 1.0};
const Rgba kBeamClear{0.60, 0.60, 0.60, 0.6};
const Rgba kBeamIgnored{0.90, 0.10, 0.10, 0.8};
const Rgba kNest{0.95, 0.80, 0.10, 0.35};
const Rgba kStart{0.40, 0.40, 0.40, 1.0};
const Rgba kFood{0.95, 0.85, 0.10, 1.0};
const Rgba kFoodCarried{0.95, 0.45, 0.05, 1.0};
const Rgba kDropOff{0.10, 0.55, 0.20, 1.0};
const Rgba kParticle{0.85, 0.15, 0.15, 0.7};

// One entity of a SceneUpdate: each primitive list is filled by a
// callback (empty when none), every required list present.
struct Entity {
  std::string id;
  std::vector<std::pair<std::string, std::string>> metadata;
  std::string arrows, cylinders, spheres, lines, texts;
};

void WriteEntity(Json* j, uint64_t t_ns, const Entity& e) {
  j->Raw("{\"timestamp\":");
  j->Time(t_ns);
  j->Raw(",\"frame_id\":\"map\",\"id\":");
  j->Str(e.id);
  j->Raw(",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":false,\"metadata\":[");
  for (size_t i = 0; i < e.metadata.size(); i++) {
    j->Raw(i ? ",{\"key\":" : "{\"key\":");
    j->Str(e.metadata[i].first);
    j->Raw(",\"value\":");
    j->Str(e.metadata[i].second);
    j->Raw("}");
  }
  j->Raw("],\"arrows\":[" + e.arrows + "],\"cubes\":[],\"spheres\":[" + e.spheres +
         "],\"cylinders\":[" + e.cylinders + "],\"lines\":[" + e.lines +
         "],\"triangles\":[],\"texts\":[" + e.texts + "],\"models\":[]}");
}

// A line primitive (type 0 strip, 1 loop, 2 list) through points (map
// frame, z = 0); thickness in metres.
// digits: decimals of the points' coordinates (4: 0.1 mm).
std::string Line(int type, const std::vector<Point2>& pts, double thickness_m, const Rgba& c,
                 const std::vector<Rgba>* colors = nullptr, int digits = 4) {
  Json j;
  j.Raw("{\"type\":" + std::to_string(type) + ",\"pose\":");
  j.Pose(0, 0, 0, 0);
  j.Raw(",\"thickness\":");
  j.Num(thickness_m);
  j.Raw(",\"scale_invariant\":false,\"points\":[");
  for (size_t i = 0; i < pts.size(); i++) {
    if (i) j.Raw(",");
    j.Vec(pts[i].x_m, pts[i].y_m, 0, digits);
  }
  j.Raw("],\"color\":");
  j.Color(c);
  j.Raw(",\"colors\":[");
  if (colors) {
    for (size_t i = 0; i < colors->size(); i++) {
      if (i) j.Raw(",");
      j.Color((*colors)[i]);
    }
  }
  j.Raw("],\"indices\":[]}");
  return j.s;
}

std::string Sphere(double x, double y, double d_m, const Rgba& c) {
  Json j;
  j.Raw("{\"pose\":");
  j.Pose(x, y, 0, 0);
  j.Raw(",\"size\":");
  j.Vec(d_m, d_m, d_m);
  j.Raw(",\"color\":");
  j.Color(c);
  j.Raw("}");
  return j.s;
}

std::string Arrow(const Pose2& p, double length_m, const Rgba& c) {
  Json j;
  j.Raw("{\"pose\":");
  j.Pose(p.x_m, p.y_m, 0, p.theta_rad);
  j.Raw(",\"shaft_length\":");
  j.Num(length_m * 0.7);
  j.Raw(",\"shaft_diameter\":");
  j.Num(length_m * 0.15);
  j.Raw(",\"head_length\":");
  j.Num(length_m * 0.3);
  j.Raw(",\"head_diameter\":");
  j.Num(length_m * 0.35);
  j.Raw(",\"color\":");
  j.Color(c);
  j.Raw("}");
  return j.s;
}

std::string Text(double x, double y, const std::string& text, const Rgba& c) {
  Json j;
  j.Raw("{\"pose\":");
  j.Pose(x, y, 0.02, 0);
  j.Raw(",\"billboard\":true,\"font_size\":14,\"scale_invariant\":true,\"color\":");
  j.Color(c);
  j.Raw(",\"text\":");
  j.Str(text);
  j.Raw("}");
  return j.s;
}

void Append(std::string* list, const std::string& item) {
  if (!list->empty()) *list += ",";
  *list += item;
}

// The 2-sigma ellipse of a 2x2 covariance (m^2) around (x, y), as a flat
// ellipsoid (a sphere primitive scaled along its axes): one primitive, not
// a polyline of dozens of points.
std::string EllipseDisc(double x, double y, double cxx, double cyy, double cxy, const Rgba& c) {
  const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
  const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double l1 = std::max(0.0, tr / 2 + disc), l2 = std::max(0.0, tr / 2 - disc);
  const double angle = 0.5 * std::atan2(2 * cxy, cxx - cyy);  // of the major axis
  Json j;
  j.Raw("{\"pose\":");
  j.Pose(x, y, 0, angle);
  j.Raw(",\"size\":");
  j.Vec(4 * std::sqrt(l1), 4 * std::sqrt(l2), 0.001);  // diameters: 2 x 2 sigma
  j.Raw(",\"color\":");
  j.Color(c);
  j.Raw("}");
  return j.s;
}

std::string Fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

std::string GridJson(uint64_t t_ns, const mapping::MapImage& m) {
  Json j;
  j.Raw("{\"timestamp\":");
  j.Time(t_ns);
  j.Raw(",\"frame_id\":\"map\",\"pose\":");
  j.Pose(m.origin_x_m, m.origin_y_m, 0, m.origin_yaw_rad);
  j.Raw(",\"column_count\":" + std::to_string(m.width) + ",\"cell_size\":{\"x\":");
  j.Num(m.resolution_m);
  j.Raw(",\"y\":");
  j.Num(m.resolution_m);
  // One uint8 a cell; MapImage rows run bottom to top, as Grid's do (row 0
  // at the pose's corner).
  j.Raw("},\"row_stride\":" + std::to_string(m.width) +
        ",\"cell_stride\":1,\"fields\":[{\"name\":\"occupancy\",\"offset\":0,\"type\":1}],"
        "\"data\":\"");
  j.Raw(Base64(m.cells.data(), m.cells.size()));
  j.Raw("\"}");
  return j.s;
}

std::string PoseJson(uint64_t t_ns, const char* frame, const Pose2& p) {
  Json j;
  j.Raw("{\"timestamp\":");
  j.Time(t_ns);
  j.Raw(",\"frame_id\":\"");
  j.Raw(frame);
  j.Raw("\",\"pose\":");
  j.Pose(p.x_m, p.y_m, 0, p.theta_rad);
  j.Raw("}");
  return j.s;
}

}  // namespace

std::string Base64(const uint8_t* data, size_t n) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 3 <= n; i += 3) {
    const uint32_t v = (uint32_t{data[i]} << 16) | (uint32_t{data[i + 1]} << 8) | data[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (n - i == 1) {
    const uint32_t v = uint32_t{data[i]} << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (n - i == 2) {
    const uint32_t v = (uint32_t{data[i]} << 16) | (uint32_t{data[i + 1]} << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

McapExporter::McapExporter(log::McapWriter* writer, const Pipeline* pipeline,
                           const TruthTrack* truth, const McapExportOptions& options)
    : w_(writer), p_(pipeline), truth_(truth && !truth->empty() ? truth : nullptr), opt_(options) {
  if (!(opt_.scene_hz > 0)) opt_.scene_hz = 10;
  if (!(opt_.particles_hz > 0)) opt_.particles_hz = 5;
  if (!(opt_.map_period_s >= 0)) opt_.map_period_s = 1;
}

bool McapExporter::WriteJson(uint16_t channel, const std::string& json) {
  return w_->Write(channel, t_ns_, json);
}

bool McapExporter::Begin() {
  const uint16_t grid = w_->AddSchema("foxglove.Grid", "jsonschema", GridSchema());
  const uint16_t pose = w_->AddSchema("foxglove.PoseInFrame", "jsonschema", PoseInFrameSchema());
  const uint16_t tf =
      w_->AddSchema("foxglove.FrameTransform", "jsonschema", FrameTransformSchema());
  const uint16_t scene = w_->AddSchema("foxglove.SceneUpdate", "jsonschema", SceneUpdateSchema());
  const uint16_t logs = w_->AddSchema("foxglove.Log", "jsonschema", LogSchema());
  if (!grid || !pose || !tf || !scene || !logs) return false;
  const std::vector<std::pair<std::string, std::string>> map_meta = {{"frame", "map"}};
  ch_known_ = w_->AddChannel(grid, "/map/known", "json", map_meta);
  ch_built_ = w_->AddChannel(grid, "/map/built", "json", map_meta);
  ch_tf_ = w_->AddChannel(tf, "/tf", "json");
  ch_estimate_ = w_->AddChannel(pose, "/estimate", "json", map_meta);
  ch_odometry_ = w_->AddChannel(pose, "/odometry", "json", {{"frame", "odom"}});
  if (truth_) ch_truth_ = w_->AddChannel(pose, "/truth", "json", map_meta);
  ch_scene_ = w_->AddChannel(scene, "/scene", "json", map_meta);
  ch_particles_ = w_->AddChannel(scene, "/particles", "json", map_meta);
  ch_events_ = w_->AddChannel(logs, "/events", "json");
  if (!ch_known_ || !ch_built_ || !ch_tf_ || !ch_estimate_ || !ch_odometry_ ||
      (truth_ && !ch_truth_) || !ch_scene_ || !ch_particles_ || !ch_events_) {
    return false;
  }
  t_ns_ = 0;
  if (const mapping::MapImage* known = KnownMap(*p_)) {
    if (!WriteJson(ch_known_, GridJson(t_ns_, *known))) return false;
  }
  // The odometry frame's origin is the start pose (state/robot_state.hpp).
  const WorldInfo& wi = p_->world();
  Json j;
  j.Raw("{\"timestamp\":");
  j.Time(t_ns_);
  j.Raw(",\"parent_frame_id\":\"map\",\"child_frame_id\":\"odom\",\"translation\":");
  j.Vec(wi.start_x_m, wi.start_y_m, 0);
  j.Raw(",\"rotation\":");
  j.Quat(wi.start_theta_rad);
  j.Raw("}");
  return WriteJson(ch_tf_, j.s);
}

bool McapExporter::TruthAt(uint64_t t_ms, Pose2* p) const {
  TruePose tp;
  if (!truth_ || !truth_->At(static_cast<double>(t_ms) / 1000.0, &tp)) return false;
  *p = {tp.x_m, tp.y_m, WrapAngle(tp.theta_rad)};
  return true;
}

bool McapExporter::WritePoses() {
  const NavEstimate& e = p_->estimate();
  if (!WriteJson(ch_estimate_, PoseJson(t_ns_, "map", {e.x_m, e.y_m, WrapAngle(e.theta_rad)}))) {
    return false;
  }
  if (p_->firmware_pose_valid() &&
      !WriteJson(ch_odometry_, PoseJson(t_ns_, "odom", PoseFromFx(p_->firmware_pose())))) {
    return false;
  }
  Pose2 t;
  if (TruthAt(p_->mission_t_ms(), &t) && !WriteJson(ch_truth_, PoseJson(t_ns_, "map", t))) {
    return false;
  }
  return true;
}

bool McapExporter::WriteScene(const Scene& s) {
  std::vector<Entity> entities;
  {
    Entity e;
    e.id = "estimate";
    e.metadata = {{"confident", s.estimate.confident ? "yes" : "no"},
                  {"sd_xy_mm", Fixed(s.estimate.sd_xy_m * 1e3, 1)},
                  {"sd_theta_deg", Fixed(s.estimate.sd_theta_rad * kRadToDeg, 2)},
                  {"mission_state", s.mission_state},
                  {"nav_mode", s.nav_mode}};
    e.arrows = Arrow(s.estimate.pose, 0.05, kEstimate);
    if (s.estimate.from_filter) {
      e.spheres = EllipseDisc(s.estimate.pose.x_m, s.estimate.pose.y_m, s.estimate.cov_xx_m2,
                              s.estimate.cov_yy_m2, s.estimate.cov_xy_m2, kEllipse);
    }
    e.texts = Text(s.estimate.pose.x_m, s.estimate.pose.y_m + 0.06, s.mission_state, kEstimate);
    entities.push_back(std::move(e));
  }
  {
    Entity e;
    e.id = "path";
    e.metadata = {{"points", std::to_string(s.path.size())},
                  {"corners", std::to_string(s.corners.size())}};
    if (s.path.size() >= 2) e.lines = Line(0, s.path, 0.004, kPath);
    for (const Point2& c : s.corners) Append(&e.spheres, Sphere(c.x_m, c.y_m, 0.012, kCorner));
    entities.push_back(std::move(e));
  }
  {
    Entity e;
    e.id = "frontiers";
    e.metadata = {{"count", std::to_string(s.frontiers.size())}};
    // One disc a frontier at its centroid, half as wide as the frontier is
    // long (1 to 5 cm): its cells would be most of the message.
    for (const SceneFrontier& f : s.frontiers) {
      const double d_m = std::clamp(f.length_m / 2, 0.01, 0.05);
      Append(&e.spheres, Sphere(f.centroid.x_m, f.centroid.y_m, d_m, kFrontier));
    }
    entities.push_back(std::move(e));
  }
  {
    Entity e;
    e.id = "ir_beams";
    std::vector<Point2> segs;
    std::vector<Rgba> colors;
    std::string raw;
    for (int k = 0; k < kIrCount; k++) {
      const SceneBeam& b = s.beams[k];
      segs.push_back(b.from);
      segs.push_back(b.to);
      const Rgba& c = b.ignored ? kBeamIgnored : (b.seen ? kBeamSeen : kBeamClear);
      colors.push_back(c);
      colors.push_back(c);
      raw += (k ? "," : "") + std::to_string(b.raw);
    }
    e.metadata = {{"raw", raw}};
    e.lines = Line(2, segs, 0.002, kBeamClear, &colors);
    entities.push_back(std::move(e));
  }
  {
    Entity e;
    e.id = "nest";
    e.metadata = {{"radius_m", Fixed(s.nest_radius_m, 3)}};
    Json j;
    j.Raw("{\"pose\":");
    j.Pose(s.nest.x_m, s.nest.y_m, 0, 0);
    j.Raw(",\"size\":");
    j.Vec(2 * s.nest_radius_m, 2 * s.nest_radius_m, 0.002);
    j.Raw(",\"bottom_scale\":1,\"top_scale\":1,\"color\":");
    j.Color(kNest);
    j.Raw("}");
    e.cylinders = j.s;
    entities.push_back(std::move(e));
  }
  {
    Entity e;
    e.id = "start";
    e.arrows = Arrow(s.start, 0.04, kStart);
    entities.push_back(std::move(e));
  }
  {
    Entity e;
    e.id = "food";
    e.metadata = {{"found", std::to_string(s.food_found)},
                  {"collected", std::to_string(s.food_collected)},
                  {"carried", std::to_string(s.food_carried)},
                  {"delivered", std::to_string(s.food_delivered)}};
    for (const SceneFood& f : s.food) {
      Append(&e.spheres,
             Sphere(f.position.x_m, f.position.y_m, 0.025, f.carried ? kFoodCarried : kFood));
      Append(&e.texts,
             Text(f.position.x_m, f.position.y_m + 0.03, "food " + std::to_string(f.id), kFood));
    }
    entities.push_back(std::move(e));
  }
  {
    Entity e;
    e.id = "drop_offs";
    e.metadata = {{"count", std::to_string(s.drop_offs.size())}};
    for (const DropOffRecord& d : s.drop_offs) {
      Append(&e.spheres, Sphere(d.est_x_m, d.est_y_m, 0.01, kDropOff));
    }
    entities.push_back(std::move(e));
  }
  if (truth_) {
    Entity e;
    e.id = "truth";
    Pose2 t;
    if (TruthAt(s.t_ms, &t)) e.arrows = Arrow(t, 0.05, kTruth);
    entities.push_back(std::move(e));
  }
  Json j;
  j.Raw("{\"deletions\":[],\"entities\":[");
  for (size_t i = 0; i < entities.size(); i++) {
    if (i) j.Raw(",");
    WriteEntity(&j, t_ns_, entities[i]);
  }
  j.Raw("]}");
  return WriteJson(ch_scene_, j.s);
}

bool McapExporter::WriteParticles(const Scene& s) {
  Entity e;
  e.id = "particles";
  e.metadata = {{"total", std::to_string(s.particles_total)},
                {"shown", std::to_string(s.particles.size())}};
  if (!s.particles.empty()) {
    // A tick from each particle's position 8 mm along its heading.
    std::vector<Point2> ticks;
    ticks.reserve(2 * s.particles.size());
    for (const SceneParticle& q : s.particles) {
      ticks.push_back({q.pose.x_m, q.pose.y_m});
      ticks.push_back({q.pose.x_m + 0.008 * std::cos(q.pose.theta_rad),
                       q.pose.y_m + 0.008 * std::sin(q.pose.theta_rad)});
    }
    e.lines = Line(2, ticks, 0.0015, kParticle, nullptr, 3);
  }
  Json j;
  j.Raw("{\"deletions\":[],\"entities\":[");
  WriteEntity(&j, t_ns_, e);
  j.Raw("]}");
  return WriteJson(ch_particles_, j.s);
}

bool McapExporter::WriteBuiltMap() {
  const uint64_t v = BuiltMapVersion(*p_);
  if (map_written_ && v == map_version_written_) return true;
  const mapping::MapImage m = BuiltMapImage(*p_);
  if (m.width == 0 || m.height == 0) return true;
  map_written_ = true;
  map_version_written_ = v;
  return WriteJson(ch_built_, GridJson(t_ns_, m));
}

bool McapExporter::Event(int level, const std::string& text) {
  Json j;
  j.Raw("{\"timestamp\":");
  j.Time(t_ns_);
  j.Raw(",\"level\":" + std::to_string(level) + ",\"message\":");
  j.Str(text);
  j.Raw(",\"name\":\"khepd\",\"file\":\"\",\"line\":0}");
  return WriteJson(ch_events_, j.s);
}

bool McapExporter::WriteEvents(const Scene& s) {
  constexpr int kInfo = 2;
  if (s.mission_state != last_state_) {
    if (!Event(kInfo, "mission state: " + last_state_ + " -> " + s.mission_state)) return false;
    last_state_ = s.mission_state;
  }
  if (s.food_found > last_found_) {
    if (!Event(kInfo, "food found: " + std::to_string(s.food_found) + " site(s) known")) {
      return false;
    }
  }
  last_found_ = s.food_found;
  if (s.food_collected > last_collected_) {
    if (!Event(kInfo, "food collected: " + std::to_string(s.food_collected) + " pick-up(s)")) {
      return false;
    }
  }
  last_collected_ = s.food_collected;
  for (size_t i = last_drop_offs_; i < s.drop_offs.size(); i++) {
    const DropOffRecord& d = s.drop_offs[i];
    if (!Event(kInfo, "drop-off: round " + std::to_string(d.round) + ", " + std::to_string(d.food) +
                          " food, " + Fixed(d.est_nest_distance_m * 1e3, 1) +
                          " mm from the nest (estimated)")) {
      return false;
    }
  }
  last_drop_offs_ = s.drop_offs.size();
  if (p_->key_presses() > last_keys_) {
    if (!Event(kInfo, "operator: food key pressed")) return false;
    last_keys_ = p_->key_presses();
  }
  return true;
}

bool McapExporter::AfterEvent() {
  if (p_->telemetry() == telemetry_) return true;  // no TELEMETRY: nothing new to show
  telemetry_ = p_->telemetry();
  const uint64_t t_ms = p_->mission_t_ms();
  t_ns_ = t_ms * 1000000u;
  scene_written_now_ = false;
  if (!WritePoses()) return false;
  const bool scene_due = t_ms >= next_scene_ms_;
  const bool map_due = t_ms >= next_map_ms_ && BuiltMapVersion(*p_) != map_version_written_;
  if (!scene_due && !map_due) return true;
  if (map_due) {
    next_map_ms_ = t_ms + static_cast<uint64_t>(opt_.map_period_s * 1000.0);
    if (!WriteBuiltMap()) return false;
  }
  if (!scene_due) return true;
  const uint64_t period_ms = std::max<uint64_t>(1, static_cast<uint64_t>(1000.0 / opt_.scene_hz));
  next_scene_ms_ = (t_ms / period_ms + 1) * period_ms;
  SceneOptions so;
  so.max_particles = opt_.max_particles;
  so.max_frontier_cells = 0;
  const Scene s = MakeScene(*p_, so);
  scene_written_now_ = true;
  if (!WriteScene(s) || !WriteEvents(s)) return false;
  if (t_ms < next_particles_ms_) return true;
  const uint64_t particles_ms =
      std::max<uint64_t>(1, static_cast<uint64_t>(1000.0 / opt_.particles_hz));
  next_particles_ms_ = (t_ms / particles_ms + 1) * particles_ms;
  return WriteParticles(s);
}

bool McapExporter::Finish() {
  if (telemetry_ == 0) return true;
  if (!WriteBuiltMap()) return false;
  if (scene_written_now_) return true;
  SceneOptions so;
  so.max_particles = opt_.max_particles;
  so.max_frontier_cells = 0;
  const Scene s = MakeScene(*p_, so);
  return WriteScene(s) && WriteParticles(s) && WriteEvents(s);
}

}  // namespace khep::app
