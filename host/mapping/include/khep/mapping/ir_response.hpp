// Khepera II IR proximity response: raw 10-bit reading against distance to
// a white target, as a monotone piecewise-linear curve, and its inverse.
//
// Integer-only (no floating point), so the fixed-point localiser and the
// m68k build can use it. The default curve is the rnr-sdk white-sheet table
// (hardware sheet section 3): 8 mm -> 1023, 10 -> 1000, 20 -> 450, 30 -> 275,
// 40 -> 190, 50 -> 150, 60 -> 125, 70 -> 110, 80 -> 100, 90 -> 90,
// 100 -> 80. UNCERTAIN: real sensors differ a lot from one another and
// drift from day to day (nihakue calibration data); pass a measured table
// where one exists. khepd's models use it on khepd's table; khep-sim's
// sensors on the simulated robot's (khep::world::IrParams::curve).
#pragma once

#include <cstdint>
#include <vector>

namespace khep::mapping {

struct IrCurvePoint {
  int32_t distance_um;  // strictly increasing along the curve
  int32_t raw;          // strictly decreasing along the curve, 0..1023 (a
                        // simulated curve may start above, at contact)
};

class IrResponse {
 public:
  // The rnr-sdk white-sheet table above.
  static std::vector<IrCurvePoint> RnrSdkWhiteTable();

  IrResponse() : IrResponse(RnrSdkWhiteTable()) {}
  // Throws std::invalid_argument unless there are >= 2 points, distances
  // strictly increase and raw values strictly decrease (startup only).
  explicit IrResponse(std::vector<IrCurvePoint> points);

  // Raw value seen at a distance, linear between table points, rounded to
  // nearest; the end values are held beyond the table.
  int32_t RawAt(int32_t distance_um) const;
  // Inverse: the distance at which the curve gives `raw`, rounded to the
  // nearest micrometre. A raw value above the first point gives the first
  // distance (saturated, the target is at least that near); below the last
  // point it gives the last distance.
  int32_t DistanceAt(int32_t raw) const;
  // |d raw / d distance| at a distance, in raw units per metre (the slope of
  // the segment that contains it; at a table point, the mean of the two
  // segments). Used to turn raw-value noise into distance noise.
  int32_t SlopeRawPerM(int32_t distance_um) const;

  const std::vector<IrCurvePoint>& points() const { return pts_; }

 private:
  std::vector<IrCurvePoint> pts_;
};

}  // namespace khep::mapping
