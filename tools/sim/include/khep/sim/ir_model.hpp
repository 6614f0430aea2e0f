// Ambient light response: the published Khepera II lamp measurements turned
// into a function of distance (hardware sheet section 3). The proximity
// curve is the simulated robot's khep::mapping::IrResponse
// (khep::world::IrParams::curve) in its smooth form, mapping::SmoothCurveMm.
#pragma once

namespace khep::sim {

// Ambient light: the fraction of the dark-to-bright range that one lamp of
// intensity 1 removes at distance d_mm, from the rnr-sdk 50 W lamp table
// read against a dark value of 500 and a bright floor of 50 (value 500 far,
// 450 at 900 mm, 400 at 550 mm, 250 at 200 mm, 100 at 100 mm, 75 at 75 mm).
// Beyond 900 mm it tails off to 0 at 2 m (our extrapolation, UNCERTAIN).
// 0..1.
double LampFraction(double d_mm);

}  // namespace khep::sim
