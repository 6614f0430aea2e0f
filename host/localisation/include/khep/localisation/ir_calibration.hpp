// One IR sensor's own response, as `khepd calibrate` fits it or a
// calibration file gives it: far-field floor, gain and the curve's shape,
// against the host's response curve (LocaliserConfig::ir_curve).
//
// The model of a reading at a wall whose reference signal (the curve's
// value minus its far value) is s:
//   raw = floor + gain * s0 * (s / s0)^exponent
// with s0 = kIrShapeRefSignalRaw. gain is the sensor's reflected signal
// relative to the curve's at s0 (about 27 mm on the rnr-sdk table), and the
// exponent bends the curve about that point: 1 is the curve itself; the
// hardware sheet's second data set (section 3, nihakue sensor 1) falls
// about as the table's signal to the power 1.5 (228 counts of signal at
// 20 mm against the table's 370, 20 at 50 mm against 70). A power law
// is the least that covers both data sets with one parameter more than a
// gain; UNCERTAIN for any other robot, which is why it is fitted.
//
// The localiser undoes the model before its beam model reads a value
// (IrShapeTable), so the beam model keeps one table for every sensor.
// Integer only (the tables are built with fx::Log2 / Exp2Neg), so a replay
// is bit-identical on every target.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace khep::localisation {

inline constexpr int32_t kIrShapeRefSignalRaw = 200;

struct IrSensorCalibration {
  int32_t floor_raw = 80;        // reading with nothing in range, counts
  int32_t gain_q16 = 65536;      // 1.0
  int32_t exponent_q16 = 65536;  // 1.0: the curve's own shape
};

// Bounds a calibration must keep (the localiser and the file loader check
// them): gains 0.25..4, exponents 0.5..2.5, floors 0..600 counts.
bool IrCalibrationValid(const IrSensorCalibration& c);

// The inverse of one sensor's model: reflected counts above its floor ->
// the reference signal s, for reflected = 0..kMaxReflected (higher values
// take the last entry). Identity for gain 1 and exponent 1.
class IrShapeTable {
 public:
  static constexpr int32_t kMaxReflected = 1100;
  IrShapeTable() = default;
  explicit IrShapeTable(const IrSensorCalibration& c);
  // reflected <= 0 passes through unchanged (noise below the floor).
  int32_t ToReference(int32_t reflected) const {
    if (reflected <= 0 || table_.empty()) return reflected;
    return table_[static_cast<size_t>(reflected > kMaxReflected ? kMaxReflected : reflected)];
  }

 private:
  std::vector<int32_t> table_;
};

}  // namespace khep::localisation
