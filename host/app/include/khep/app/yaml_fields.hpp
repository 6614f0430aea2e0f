// Reading fields of khepd's YAML files (configuration, world) with errors
// that name the file, the field and the problem (ConfigError), for
// khepd_config.cpp, and writing the curves they hold. (World files are read
// by khep::world.)
#ifndef KHEP_HOST_APP_YAML_FIELDS_HPP_
#define KHEP_HOST_APP_YAML_FIELDS_HPP_

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <string>

namespace khep::app::yaml_fields {

// Throws ConfigError "FILE: field 'FIELD': PROBLEM".
[[noreturn]] void Fail(const std::string& file, const std::string& field,
                       const std::string& problem);
// A node as an error message shows it: 'value', a list, a mapping, nothing.
std::string Show(const YAML::Node& n);
// A finite number in [lo, hi], or Fail.
double Number(const std::string& file, const YAML::Node& n, const std::string& field, double lo,
              double hi);

// A response curve as its files hold it, "[[distance_mm, counts], ...]"
// (curve_mm_raw of ir_model, lamp_model and a calibration file): each
// point's distance_um in mm with 3 decimals, and counts(point).
template <class Points, class Counts>
std::string CurveMmRaw(const Points& points, Counts counts) {
  std::string out = "[";
  char buf[64];
  for (size_t i = 0; i < points.size(); i++) {
    std::snprintf(buf, sizeof buf, "%s[%.3f, %d]", i ? ", " : "", points[i].distance_um / 1000.0,
                  static_cast<int>(counts(points[i])));
    out += buf;
  }
  return out + "]";
}

}  // namespace khep::app::yaml_fields

#endif  // KHEP_HOST_APP_YAML_FIELDS_HPP_
