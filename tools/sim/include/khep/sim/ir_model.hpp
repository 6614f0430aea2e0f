// Sensor response curves: the published Khepera II measurements turned into
// functions of distance (hardware sheet section 3).
#pragma once

#include <utility>
#include <vector>

namespace khep::sim {

// Monotone piecewise-cubic interpolation through (x, y) points (Fritsch and
// Carlson, "Monotone piecewise cubic interpolation", SIAM J. Numer. Anal.
// 17(2), 1980): passes through every point, never overshoots between them.
// Outside the first/last x it returns the first/last y.
class MonotoneCurve {
 public:
  explicit MonotoneCurve(std::vector<std::pair<double, double>> points);
  double operator()(double x) const;

 private:
  std::vector<double> x_, y_, m_;  // knots, values, tangents
};

// Nominal far-field reading implied by the rnr-sdk table (80 at 100 mm,
// AngusP's fitted floor 79.2).
constexpr double kIrTableFloor = 80;

// The raw proximity value of a nominal sensor facing a white wall at d_mm,
// floor included: the rnr-sdk white-sheet table (8 mm 1023, 10 mm 1000,
// 20 mm 450, 30 mm 275, 40 mm 190, 50 mm 150, 60 mm 125, 70 mm 110, 80 mm 100,
// 90 mm 90, 100 mm 80) interpolated by MonotoneCurve. Below 8 mm the curve
// rises to 1529 at contact, the top of AngusP's fitted logistic (UNCERTAIN;
// it only matters for sensors with gain < 1, which still saturate at
// contact). Not clamped to 1023.
double IrWhiteWall(double d_mm);

// The reflected part: IrWhiteWall(d) - kIrTableFloor, 0 at 100 mm and beyond.
double IrSignal(double d_mm);

// Ambient light: the fraction of the dark-to-bright range that one lamp of
// intensity 1 removes at distance d_mm, from the rnr-sdk 50 W lamp table
// read against a dark value of 500 and a bright floor of 50 (value 500 far,
// 450 at 900 mm, 400 at 550 mm, 250 at 200 mm, 100 at 100 mm, 75 at 75 mm).
// Beyond 900 mm it tails off to 0 at 2 m (our extrapolation, UNCERTAIN).
// 0..1.
double LampFraction(double d_mm);

}  // namespace khep::sim
