// Reading fields of khepd's YAML files (configuration, world) with errors
// that name the file, the field and the problem (ConfigError), for
// khepd_config.cpp. (World files are read by khep::world.)
#ifndef KHEP_HOST_APP_YAML_FIELDS_HPP_
#define KHEP_HOST_APP_YAML_FIELDS_HPP_

#include <yaml-cpp/yaml.h>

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

}  // namespace khep::app::yaml_fields

#endif  // KHEP_HOST_APP_YAML_FIELDS_HPP_
