// Smooth forms of measured response curves, in floating point (host only;
// the fixed-point models use IrResponse's integer, piecewise-linear form).
#pragma once

#include <utility>
#include <vector>

#include "khep/mapping/ir_response.hpp"

namespace khep::mapping {

// Monotone piecewise-cubic interpolation through (x, y) points (Fritsch and
// Carlson, "Monotone piecewise cubic interpolation", SIAM J. Numer. Anal.
// 17(2), 1980): passes through every point, never overshoots between them.
// Outside the first/last x it returns the first/last y.
class MonotoneCubic {
 public:
  explicit MonotoneCubic(std::vector<std::pair<double, double>> points);
  double operator()(double x) const;

 private:
  std::vector<double> x_, y_, m_;  // knots, values, tangents
};

// The same curve as `curve`, through the same points, but smooth between
// them: raw value (double) against distance in millimetres. A physical
// sensor's response has no corners at the table's points; this is the form
// the simulated robot's sensors read, while khepd's models use the linear
// IrResponse::RawAt, so the two differ between points as a model and a
// real sensor do.
MonotoneCubic SmoothCurveMm(const IrResponse& curve);

}  // namespace khep::mapping
