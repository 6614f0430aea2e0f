// khepd's model of the ambient-light sensors seeing the lamps it has found
// (the localiser's lamp update, localisation/lamp_model.hpp), from the
// config file's `lamp_model:` section:
//
//   lamp_model:
//     enabled: false          # the lamp update (off: lamps are food only).
//                             # Off by default: on tuning seeds 101-103 it
//                             # made widebox and tworooms worse
//                             # (localisation/README.md, "Lamps as
//                             # landmarks")
//     min_fixes: 2            # pick-ups on a confident estimate that must
//                             # agree on a lamp's place before it is used
//                             # (task::FoodSensing::landmark_min_fixes)
//     curve_mm_raw: [[75, 425], [100, 400], [200, 250], [550, 100], [900, 50]]
//                             # light counts (dark - reading) of a sensor
//                             # facing the lamp at each distance; default:
//                             # rnr-sdk's 50 W lamp (hardware sheet 3)
//     dark_raw: 500           # the curve's "far away" reading
//     saturated_raw: 50       # full light; readings at or below say only that
//     back_pct: 10            # light reaching a sensor facing away (UNCERTAIN)
//     occluded_pct: 20        # light of a lamp behind a wall (UNCERTAIN)
//     sigma_raw: 15           # reading noise, counts
//     relative_pct: 30        # more noise, per cent of the expected light
//     bright_tail_pct: 15     # readings brighter than expected (other light)
//     random_pct: 5           # readings of any value
//     weight: 0.15            # power the eight readings' product is raised to
//     max_lamp_sd_mm: 60      # lamps known worse than this are left out
//
// Errors name the file and the field (ConfigError).
#ifndef KHEP_HOST_APP_LAMP_MODEL_CONFIG_HPP_
#define KHEP_HOST_APP_LAMP_MODEL_CONFIG_HPP_

#include <string>

#include "khep/localisation/lamp_model.hpp"

namespace YAML {
class Node;
}

namespace khep::app {

struct LampModelConfig {
  bool enabled = false;
  int min_fixes = 2;
  localisation::LampModelParams params;
};

// Applies a `lamp_model:` node of the config file `file` onto *m.
void ApplyLampModel(const YAML::Node& n, const std::string& file, LampModelConfig* m);
// The section as the stored config (config.yaml) writes it.
std::string LampModelYaml(const LampModelConfig& m);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_LAMP_MODEL_CONFIG_HPP_
