#include "khep/app/ir_model_config.hpp"

#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>

#include "khep/app/khepd_config.hpp"
#include "khep/app/yaml_fields.hpp"

namespace khep::app {
namespace {

using yaml_fields::CurveMmRaw;
using yaml_fields::Fail;
using yaml_fields::Number;
using yaml_fields::Show;

constexpr int kSensors = 8;

void Keys(const std::string& file, const YAML::Node& n, const std::string& field,
          const std::set<std::string>& allowed) {
  if (!n.IsMap()) Fail(file, field, "expected a mapping, got " + Show(n));
  for (const auto& kv : n) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(file, field + "." + k, "unknown key (expected one of: " + list + ")");
    }
  }
}

int32_t Q16(double v) { return static_cast<int32_t>(std::lround(v * 65536.0)); }

std::vector<localisation::IrSensorCalibration> ReadSensors(const std::string& file,
                                                           const YAML::Node& n,
                                                           const std::string& field) {
  if (!n.IsSequence())
    Fail(file, field,
         "expected a list of " + std::to_string(kSensors) + " sensors, got " + Show(n));
  if (n.size() != static_cast<size_t>(kSensors)) {
    Fail(file, field,
         "expected " + std::to_string(kSensors) + " sensors (0..7), got " +
             std::to_string(n.size()));
  }
  std::vector<localisation::IrSensorCalibration> out;
  for (size_t j = 0; j < n.size(); j++) {
    const std::string f = field + "[" + std::to_string(j) + "]";
    const YAML::Node e = n[j];
    Keys(file, e, f,
         {"sensor", "floor_raw", "gain", "curve_exponent", "samples", "near_samples",
          "rms_misfit_raw"});
    if (e["sensor"] && Number(file, e["sensor"], f + ".sensor", 0, kSensors - 1) != j)
      Fail(file, f + ".sensor", "expected " + std::to_string(j) + " (sensors in order 0..7)");
    for (const char* k : {"floor_raw", "gain", "curve_exponent"})
      if (!e[k]) Fail(file, f + "." + k, "missing");
    localisation::IrSensorCalibration c;
    c.floor_raw =
        static_cast<int32_t>(std::lround(Number(file, e["floor_raw"], f + ".floor_raw", 0, 600)));
    c.gain_q16 = Q16(Number(file, e["gain"], f + ".gain", 0.25, 4));
    c.exponent_q16 = Q16(Number(file, e["curve_exponent"], f + ".curve_exponent", 0.5, 2.5));
    out.push_back(c);
  }
  return out;
}

std::vector<mapping::IrCurvePoint> ReadCurve(const std::string& file, const YAML::Node& n,
                                             const std::string& field) {
  if (!n.IsSequence() || n.size() < 2)
    Fail(file, field, "expected a list of [distance_mm, raw] pairs, got " + Show(n));
  std::vector<mapping::IrCurvePoint> pts;
  for (size_t i = 0; i < n.size(); i++) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (!n[i].IsSequence() || n[i].size() != 2) Fail(file, f, "expected [distance_mm, raw]");
    const double mm = Number(file, n[i][0], f + "[0]", 0, 200);
    const double raw = Number(file, n[i][1], f + "[1]", 0, 2000);
    pts.push_back(
        {static_cast<int32_t>(std::lround(mm * 1000)), static_cast<int32_t>(std::lround(raw))});
  }
  try {
    mapping::IrResponse check(pts);
  } catch (const std::invalid_argument&) {
    Fail(file, field, "distances must increase and readings fall along the curve");
  }
  return pts;
}

}  // namespace

void ApplyIrModel(const YAML::Node& n, const std::string& file, IrModelConfig* m) {
  Keys(file, n, "ir_model",
       {"cone_deg", "rays", "reading_noise_pct", "floor_noise_raw", "curve_mm_raw", "calibration",
        "sensors"});
  if (n["cone_deg"]) m->cone_deg = Number(file, n["cone_deg"], "ir_model.cone_deg", 0, 90);
  if (n["rays"]) {
    const double r = Number(file, n["rays"], "ir_model.rays", 1, 15);
    if (r != std::floor(r)) Fail(file, "ir_model.rays", "expected a whole number of rays");
    m->rays = static_cast<int>(r);
  }
  if (n["reading_noise_pct"])
    m->reading_noise_pct =
        Number(file, n["reading_noise_pct"], "ir_model.reading_noise_pct", 0, 100);
  if (n["floor_noise_raw"]) {
    const double v = Number(file, n["floor_noise_raw"], "ir_model.floor_noise_raw", 0, 200);
    m->floor_noise_raw = static_cast<int>(std::lround(v));
  }
  if (n["curve_mm_raw"]) m->curve = ReadCurve(file, n["curve_mm_raw"], "ir_model.curve_mm_raw");
  if (n["calibration"] && n["sensors"])
    Fail(file, "ir_model.calibration", "give a calibration file or sensors, not both");
  if (n["calibration"]) {
    if (!n["calibration"].IsScalar()) Fail(file, "ir_model.calibration", "expected a file name");
    LoadIrCalibrationFile(n["calibration"].Scalar(), m);
  }
  if (n["sensors"]) {
    m->sensors = ReadSensors(file, n["sensors"], "ir_model.sensors");
    m->calibration_source = file;
  }
}

void LoadIrCalibrationFile(const std::string& path, IrModelConfig* m) {
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    throw ConfigError(path + ": " +
                      (S_ISDIR(st.st_mode) ? "is a directory" : "not a regular file") +
                      ", not an IR calibration file");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open the IR calibration file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) Fail(path, "(top level)", "expected a mapping, got " + Show(root));
  Keys(path, root, "(top level)",
       {"format", "sensors", "world", "start", "curve_mm_raw", "cone_deg", "rays", "robot_time_s",
        "samples"});
  if (!root["format"] || !root["format"].IsScalar() ||
      root["format"].Scalar() != "khepd-ir-calibration 1")
    Fail(path, "format",
         "expected 'khepd-ir-calibration 1', got " +
             (root["format"] ? Show(root["format"]) : std::string("nothing")));
  if (!root["sensors"]) Fail(path, "sensors", "missing");
  m->sensors = ReadSensors(path, root["sensors"], "sensors");
  m->calibration_source = path;
}

std::string IrModelYaml(const IrModelConfig& m) {
  std::ostringstream o;
  char buf[96];
  o << "ir_model:\n";
  std::snprintf(buf, sizeof buf, "%.3f", m.cone_deg);
  o << "  cone_deg: " << buf << "\n";
  o << "  rays: " << m.rays << "\n";
  std::snprintf(buf, sizeof buf, "%.1f", m.reading_noise_pct);
  o << "  reading_noise_pct: " << buf << "\n";
  o << "  floor_noise_raw: " << m.floor_noise_raw << "\n";
  o << "  curve_mm_raw: "
    << CurveMmRaw(m.curve, [](const mapping::IrCurvePoint& q) { return q.raw; }) << "\n";
  if (!m.sensors.empty()) {
    if (!m.calibration_source.empty()) o << "  # calibration from " << m.calibration_source << "\n";
    o << "  sensors:\n";
    for (size_t j = 0; j < m.sensors.size(); j++) {
      const localisation::IrSensorCalibration& c = m.sensors[j];
      std::snprintf(buf, sizeof buf,
                    "    - {sensor: %zu, floor_raw: %d, gain: %.6f, curve_exponent: %.6f}\n", j,
                    c.floor_raw, c.gain_q16 / 65536.0, c.exponent_q16 / 65536.0);
      o << buf;
    }
  }
  return o.str();
}

void ApplyIrModelTo(const IrModelConfig& m, localisation::LocaliserConfig* c) {
  c->beam_map.cone_rays = m.rays;
  c->beam_map.cone_half_mdeg = static_cast<int32_t>(std::lround(m.cone_deg * 500.0));
  c->ir.raw_noise_pm = static_cast<int32_t>(std::lround(m.reading_noise_pct * 10.0));
  c->ir.floor_noise_raw = m.floor_noise_raw;
  c->ir_curve = m.curve;
  c->ir_calibration = m.sensors;
}

std::string IrCalibrationYaml(const std::string& comment,
                              const std::vector<localisation::IrSensorCalibration>& sensors,
                              const std::vector<std::string>& sensor_extra,
                              const std::string& extra) {
  std::ostringstream o;
  char buf[128];
  o << comment;
  o << "format: khepd-ir-calibration 1\n";
  o << extra;
  o << "sensors:\n";
  for (size_t j = 0; j < sensors.size(); j++) {
    const localisation::IrSensorCalibration& c = sensors[j];
    std::snprintf(buf, sizeof buf,
                  "  - {sensor: %zu, floor_raw: %d, gain: %.4f, curve_exponent: %.4f", j,
                  c.floor_raw, c.gain_q16 / 65536.0, c.exponent_q16 / 65536.0);
    o << buf << (j < sensor_extra.size() ? sensor_extra[j] : std::string()) << "}\n";
  }
  return o.str();
}

}  // namespace khep::app
