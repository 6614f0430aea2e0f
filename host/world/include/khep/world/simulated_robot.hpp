// The simulated robot of a world file: its true geometry, wheel slip and
// odometry error, IR and ambient sensors. These are the simulator's figures
// for the robot it simulates (khep-sim reads them; khep-eval and the tests
// pass them on to it). khepd's models never take their constants from here:
// the daemon has its own configuration for the real robot, so the two can
// differ, as they do on hardware.
//
// Defaults: every default below is the simulator's honest reading of
// ../shared/khepera2-hardware.md (section named at each field). Values that
// no source pins down are marked UNCERTAIN; all of them can be set in the
// world file (world_io.hpp lists the keys).
//
// Units: metres and radians unless a name says otherwise. Robot frame: x
// forward, y left.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "khep/mapping/ir_response.hpp"
#include "khep/pose.hpp"

namespace khep::world {

// The simulated robot's true geometry (before the seeded systematic errors
// of SlipParams). The firmware keeps its own nominal constants
// (khep/robot.h), so any difference is an odometry error, as on the robot.
struct RobotParams {
  double wheel_base_m = 0.053;   // hardware sheet 1: 52..53 usual, UNCERTAIN
  double pulse_m = 0.00008;      // wheel travel per encoder pulse, sheet 2
  double body_radius_m = 0.035;  // 70 mm body, sheet 1
  // First-order time constant of each wheel's speed controller. UNCERTAIN:
  // no source measures the step response; the default PID (Kp 3800) is
  // stiff, so tens of milliseconds.
  double speed_tau_s = 0.03;
};

// Wheel slip and odometry error, all seeded.
struct SlipParams {
  // Systematic errors are drawn once per run from N(0, sigma^2) unless
  // given explicitly. The true wheel base is wheel_base_m * (1 + error);
  // wheel k moves the ground by its encoder travel * (1 + scale error k).
  // UNCERTAIN magnitudes: the published wheel bases spread 52..53 mm
  // (about 2 %), pulse sizes 0.080..0.083 mm (about 4 %); we take 2 % for
  // the wheel base and 1 % per wheel as one robot's deviation from nominal.
  double wheel_base_sigma = 0.02;
  double wheel_scale_sigma = 0.01;
  std::optional<double> wheel_base_error;  // fixed value instead of a draw
  std::optional<double> left_scale_error;
  std::optional<double> right_scale_error;
  // Random slip: each physics step adds N(0, noise^2 * |d|) metres to a
  // wheel's ground travel d, so the variance grows with distance and does
  // not depend on the step rate (a random walk, as in the odometry model of
  // Probabilistic Robotics, ch. 5). Units: m per sqrt(m). UNCERTAIN; 3 mm
  // standard deviation after 1 m of travel.
  double noise_m_per_sqrt_m = 0.003;
};

// One IR sensor's mounting: its pose in the robot frame (position on the
// body, theta_rad the direction it points).
using IrPose = Pose2;

// The rnr-sdk white-sheet table (hardware sheet section 3; 8 mm 1023 ..
// 100 mm 80, mapping::IrResponse::RnrSdkWhiteTable()) with a contact point
// in front: 1529 raw at 0 mm, the top of AngusP's fitted logistic (UNCERTAIN;
// above the ADC range, it only matters for sensors with gain < 1, which
// still saturate at contact). Its floor is the table's 80 at 100 mm
// (AngusP's fitted floor is 79.2).
std::vector<mapping::IrCurvePoint> DefaultIrCurve();

// Proximity sensors (hardware sheet section 3).
struct IrParams {
  // Default poses: the Webots Khepera2 column of the hardware sheet (see
  // DefaultIrPoses() for why).
  std::array<IrPose, kIrCount> poses{};
  // What a nominal sensor (gain 1) reads facing a white wall, against the
  // distance along its axis, far-field floor included; curve_floor is the
  // curve's own far value. The reflected signal is RawAt(d) - curve_floor,
  // at least 0; the drawn floor and gain below then make one sensor's
  // reading from it.
  mapping::IrResponse curve{DefaultIrCurve()};
  int curve_floor = 80;
  double cone_rad = 30 * kDegToRad;  // full cone, rnr-sdk's 30 degrees
  int rays = 5;                      // rays cast over the cone
  double max_range_m = 0.12;         // beyond this the sensor sees nothing
  // Per-sensor spread, drawn once per run: gain ~ N(1, gain_sigma^2)
  // clamped to [0.5, 1.5] scales the reflected signal; the far-field
  // floor ~ N(floor_mean, floor_sigma^2) clamped to [0, 200] is what the
  // sensor reads with nothing in range. The nihakue calibration data show
  // floors from 0..68 (sensor 4) to 136..164 (sensor 7) and large gain
  // differences; the rnr-sdk table's far value is about 80.
  double gain_sigma = 0.15;
  double floor_mean = 80;
  double floor_sigma = 40;
  // Fixed per-sensor values in place of the draws (a robot whose gains and
  // floors a test knows exactly, e.g. for khepd calibrate). The draws are
  // made all the same, so the rest of the run is the one without these.
  std::optional<std::array<double, kIrCount>> fixed_gain;
  std::optional<std::array<double, kIrCount>> fixed_floor;
  // Noise per reading: the signal is multiplied by (1 + N(0, mult^2)) and
  // N(0, floor_noise^2) counts are added. Michel's simulator uses
  // 0.9..1.1x, KiKS 10..25 % relative error plus 1 % background.
  double mult_noise = 0.10;
  double floor_noise = 5;
  int saturation = 1023;  // readings clamp here (real sensors top at 1020..1023)
  int refresh_ms = 20;    // the BIOS refresh period, sheet 3
};

// Ambient light sensors (hardware sheet section 3).
struct AmbientParams {
  // Each sensor's reading in the dark is drawn once per run, uniform in
  // [dark_min, dark_max] (450..520 in the sources).
  double dark_min = 450;
  double dark_max = 520;
  double bright = 50;        // reading in full light (Michel's floor of 50)
  double mult_noise = 0.03;  // relative noise per reading (sources: 1..10 %)
  double add_noise = 2;      // counts
  double occlusion = 0.3;    // light fraction left when a wall blocks the lamp
};

// The Webots-derived sensor poses of hardware sheet section 1 (mm, degrees:
// 0 (15, 27) 63; 1 (22, 21) 34; 2 (29, 7) 0; 3 (29, -7) 0; 4 (22, -21) -36;
// 5 (15, -27) -68; 6 (-29, -7) 180; 7 (-29, 7) 180). Chosen because it is the
// only column measured off a Khepera II body model (all sensors sit about
// 30 mm from the centre of the 70 mm body, where the others put some at
// 26 mm, inside the shell) and because its side sensors at about 65 degrees
// agree with nihakue's independent note that sensors 0 and 5 do not point
// at 90 degrees.
std::array<IrPose, kIrCount> DefaultIrPoses();

}  // namespace khep::world
