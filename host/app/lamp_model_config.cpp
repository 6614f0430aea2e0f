#include "khep/app/lamp_model_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>

#include "khep/app/yaml_fields.hpp"

namespace khep::app {
namespace {

using yaml_fields::CurveMmRaw;
using yaml_fields::Fail;
using yaml_fields::Number;
using yaml_fields::Show;

int32_t Round(double v) { return static_cast<int32_t>(std::lround(v)); }

std::vector<localisation::LampCurvePoint> ReadLampCurve(const std::string& file,
                                                        const YAML::Node& n,
                                                        const std::string& field) {
  if (!n.IsSequence() || n.size() < 2)
    Fail(file, field,
         "expected a list of at least 2 [distance_mm, light_counts] pairs, got " + Show(n));
  std::vector<localisation::LampCurvePoint> pts;
  for (size_t i = 0; i < n.size(); i++) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (!n[i].IsSequence() || n[i].size() != 2)
      Fail(file, f, "expected [distance_mm, light_counts]");
    const double mm = Number(file, n[i][0], f + "[0]", 1, 5000);
    const double light = Number(file, n[i][1], f + "[1]", 0, 1023);
    if (!pts.empty() &&
        (Round(mm * 1000) <= pts.back().distance_um || Round(light) >= pts.back().light_raw))
      Fail(file, f, "distances must increase and light counts fall along the curve");
    pts.push_back({Round(mm * 1000), Round(light)});
  }
  return pts;
}

}  // namespace

void ApplyLampModel(const YAML::Node& n, const std::string& file, LampModelConfig* m) {
  const std::set<std::string> allowed = {
      "enabled",    "min_fixes",    "curve_mm_raw",  "dark_raw",     "saturated_raw",
      "back_pct",   "occluded_pct", "sigma_raw",     "relative_pct", "bright_tail_pct",
      "random_pct", "weight",       "max_lamp_sd_mm"};
  if (!n.IsMap()) Fail(file, "lamp_model", "expected a mapping, got " + Show(n));
  for (const auto& kv : n) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(file, "lamp_model." + k, "unknown key (expected one of: " + list + ")");
    }
  }
  localisation::LampModelParams& p = m->params;
  if (n["enabled"]) {
    const std::string v = n["enabled"].IsScalar() ? n["enabled"].Scalar() : "";
    if (v != "true" && v != "false")
      Fail(file, "lamp_model.enabled", "expected true or false, got " + Show(n["enabled"]));
    m->enabled = v == "true";
  }
  if (n["min_fixes"]) {
    const double v = Number(file, n["min_fixes"], "lamp_model.min_fixes", 1, 100);
    if (v != std::floor(v)) Fail(file, "lamp_model.min_fixes", "expected a whole number");
    m->min_fixes = static_cast<int>(v);
  }
  if (n["curve_mm_raw"])
    p.curve = ReadLampCurve(file, n["curve_mm_raw"], "lamp_model.curve_mm_raw");
  auto counts = [&](const char* key, double lo, double hi, int32_t* out) {
    if (n[key]) *out = Round(Number(file, n[key], std::string("lamp_model.") + key, lo, hi));
  };
  auto per_mille = [&](const char* key, int32_t* out) {
    if (n[key]) *out = Round(10 * Number(file, n[key], std::string("lamp_model.") + key, 0, 100));
  };
  counts("dark_raw", 1, 1023, &p.reference_dark_raw);
  counts("saturated_raw", 0, 1022, &p.saturated_raw);
  if (p.saturated_raw >= p.reference_dark_raw)
    Fail(file, "lamp_model.saturated_raw",
         "must be below dark_raw (" + std::to_string(p.reference_dark_raw) + " counts)");
  counts("sigma_raw", 1, 500, &p.sigma_raw);
  per_mille("back_pct", &p.back_pm);
  per_mille("occluded_pct", &p.occluded_pm);
  per_mille("relative_pct", &p.relative_pm);
  per_mille("bright_tail_pct", &p.z_bright_pm);
  per_mille("random_pct", &p.z_rand_pm);
  if (p.z_rand_pm == 0) Fail(file, "lamp_model.random_pct", "must be above 0 (a robust tail)");
  if (p.z_bright_pm + p.z_rand_pm >= 1000)
    Fail(file, "lamp_model.bright_tail_pct", "bright_tail_pct + random_pct must be below 100");
  p.z_hit_pm = 1000 - p.z_bright_pm - p.z_rand_pm;
  if (n["weight"])
    p.weight_pm = Round(1000 * Number(file, n["weight"], "lamp_model.weight", 0.001, 1));
  if (n["max_lamp_sd_mm"])
    p.max_lamp_sd_um =
        Round(1000 * Number(file, n["max_lamp_sd_mm"], "lamp_model.max_lamp_sd_mm", 0, 1000));
}

std::string LampModelYaml(const LampModelConfig& m) {
  const localisation::LampModelParams& p = m.params;
  std::ostringstream o;
  char buf[96];
  o << "lamp_model:\n";
  o << "  enabled: " << (m.enabled ? "true" : "false") << "\n";
  o << "  min_fixes: " << m.min_fixes << "\n";
  o << "  curve_mm_raw: " << CurveMmRaw(p.curve, [](const localisation::LampCurvePoint& q) {
    return q.light_raw;
  }) << "\n";
  o << "  dark_raw: " << p.reference_dark_raw << "\n";
  o << "  saturated_raw: " << p.saturated_raw << "\n";
  std::snprintf(buf, sizeof buf, "%.1f", p.back_pm / 10.0);
  o << "  back_pct: " << buf << "\n";
  std::snprintf(buf, sizeof buf, "%.1f", p.occluded_pm / 10.0);
  o << "  occluded_pct: " << buf << "\n";
  o << "  sigma_raw: " << p.sigma_raw << "\n";
  std::snprintf(buf, sizeof buf, "%.1f", p.relative_pm / 10.0);
  o << "  relative_pct: " << buf << "\n";
  std::snprintf(buf, sizeof buf, "%.1f", p.z_bright_pm / 10.0);
  o << "  bright_tail_pct: " << buf << "\n";
  std::snprintf(buf, sizeof buf, "%.1f", p.z_rand_pm / 10.0);
  o << "  random_pct: " << buf << "\n";
  std::snprintf(buf, sizeof buf, "%.3f", p.weight_pm / 1000.0);
  o << "  weight: " << buf << "\n";
  std::snprintf(buf, sizeof buf, "%.1f", p.max_lamp_sd_um / 1000.0);
  o << "  max_lamp_sd_mm: " << buf << "\n";
  return o.str();
}

}  // namespace khep::app
