// khepd's own model of the IR proximity sensors (the localiser's beam
// model), from the config file's `ir_model:` section and a calibration file
// written by `khepd calibrate` (`khepd run --ir-calibration FILE`).
//
//   ir_model:
//     cone_deg: 30            # full cone of one sensor (hardware sheet 1:
//                             # rnr-sdk 30, KiKS up to 120; UNCERTAIN)
//     rays: 5                 # rays cast over the cone (1 = the axis only)
//     reading_noise_pct: 18   # relative noise on the reflected signal
//     floor_noise_raw: 6      # counts of noise whatever the distance
//     curve_mm_raw: [[8, 1023], [10, 1000], ...]   # default: rnr-sdk table
//     calibration: PATH       # a khepd calibrate file (as --ir-calibration)
//     sensors: [...]          # the same per-sensor list, inline
//
// Calibration file (YAML; every field but `sensors` is for the reader):
//
//   format: khepd-ir-calibration 1
//   sensors:                  # one per IR sensor, in read-out order 0..7
//     - {sensor: 0, floor_raw: 80.0, gain: 1.000, curve_exponent: 1.000}
//   ...                       # plus what calibrate reports (samples, misfit)
//
// floor_raw: the reading with nothing in range (counts); gain: the
// reflected signal relative to the curve's (at 200 counts of signal);
// curve_exponent: the curve's shape (localisation/ir_calibration.hpp).
// Errors name the file and the field (ConfigError).
#ifndef KHEP_HOST_APP_IR_MODEL_CONFIG_HPP_
#define KHEP_HOST_APP_IR_MODEL_CONFIG_HPP_

#include <string>
#include <vector>

#include "khep/localisation/ir_calibration.hpp"
#include "khep/localisation/localiser.hpp"
#include "khep/mapping/ir_response.hpp"

namespace YAML {
class Node;
}

namespace khep::app {

struct IrModelConfig {
  double cone_deg = 30;
  int rays = 5;
  double reading_noise_pct = 18;
  int floor_noise_raw = 6;
  std::vector<mapping::IrCurvePoint> curve = mapping::IrResponse::RnrSdkWhiteTable();
  std::vector<localisation::IrSensorCalibration> sensors;  // empty: no calibration
  std::string calibration_source;                          // the file the sensors came from, if any
};

// Applies an `ir_model:` node of the config file `file` onto *m.
void ApplyIrModel(const YAML::Node& n, const std::string& file, IrModelConfig* m);
// Reads a calibration file into m->sensors (and calibration_source).
void LoadIrCalibrationFile(const std::string& path, IrModelConfig* m);
// The section as ToYaml writes it (sensors inline, so a replay needs no file).
std::string IrModelYaml(const IrModelConfig& m);
// The localiser's configuration from it.
void ApplyIrModelTo(const IrModelConfig& m, localisation::LocaliserConfig* c);

// A calibration file's text (calibrate writes it): header comment lines
// (each "# ...\n"), the sensors with, per sensor, more inline fields
// (", samples: 412"), and more top-level lines (each ending in "\n").
std::string IrCalibrationYaml(const std::string& comment,
                              const std::vector<localisation::IrSensorCalibration>& sensors,
                              const std::vector<std::string>& sensor_extra,
                              const std::string& extra);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_IR_MODEL_CONFIG_HPP_
