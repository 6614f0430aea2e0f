// One localisation trial in khep::sim: a simulated Khepera II (physics,
// wheel slip, IR cones with per-sensor gain and floor, all from the
// hardware sheet) drives for a while under a seeded wall-following driver,
// the host odometry integrates its encoder counters (khep/odom.h, nominal
// robot constants), and a Localiser runs on the odometry and the raw IR
// readings every 20 ms telemetry frame, as khepd would. The trial scores
// the estimate against the simulator's true pose.
//
// Three kinds of trial:
//   kKnown   StartAt(true start pose): tracking error (RMSE, worst case);
//   kGlobal  StartGlobal(): time until converged;
//   kKidnap  known start, then the robot is carried to a random free pose
//            (new heading too) at kidnap_at_s: time until re-converged.
// "Converged" at time t: from t on the estimate stays within
// converge_pos_m and converge_theta_rad of the truth for hold_s (or to the
// end of the run, if that is at least hold_s away); the time is counted
// from the start (kGlobal) or the kidnap (kKidnap), and the driver never
// stops, so it is also time spent driving.
//
// The driver uses the simulator's true pose and map (it is the test
// harness, not the robot): it follows a wall at wall_gap_m from the body on
// a random side, and every 15..40 s (once beside a wall) spins in place by
// 90..540 deg and crosses open floor to the next wall; a wall lost at an
// outside corner for 2.5 s also ends the following with a crossing. Doubles are fine here: this is
// a measuring program, not a per-update path of the filter.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "khep/localisation/localiser.hpp"
#include "khep/pose.hpp"
#include "khep/sim/world.hpp"

namespace khep::localisation::trial {

enum class Kind { kKnown, kGlobal, kKidnap };

struct TrialConfig {
  Kind kind = Kind::kKnown;
  uint64_t seed = 1;  // simulator seed; the driver and kidnap use streams of it
  double duration_s = 300;
  double kidnap_at_s = 60;  // kKidnap only
  double converge_pos_m = 0.05;
  double converge_theta_rad = 10 * khep::kPi / 180;
  double hold_s = 10;
  double wall_gap_m = 0.025;  // body edge to wall while following
  double speed_m_s = 0.048;   // 6 speed units
  LocaliserConfig loc;
  FILE* trace = nullptr;  // per-frame CSV when set
};

struct TrialResult {
  // Scored frames: all (kKnown), after convergence (kGlobal, kKidnap).
  double rmse_pos_m = 0, rmse_theta_rad = 0, max_pos_m = 0;
  // Dead reckoning from the true start over the whole run (kKnown only).
  double dr_rmse_pos_m = 0, dr_rmse_theta_rad = 0, dr_final_pos_m = 0;
  double converged_s = -1;        // kGlobal / kKidnap; -1 = never
  double first_confident_s = -1;  // after the start / kidnap
  // Frames where the estimate claimed confidence, and of those, how many
  // were more than 50 mm or 10 deg off (the task layer would be misled).
  int frames = 0, confident_frames = 0, confident_wrong_frames = 0;
  double worst_confident_err_m = 0;
  int updates = 0;            // filter corrections
  double distance_m = 0;      // true path length
  double mean_update_us = 0;  // wall clock per Localiser::Update that ran
  uint32_t max_particles = 0;
  RecoveryCounts recovery;  // the filter's losses and how they ended
  // Relative RMS error over the IR sensors of the localiser's gain estimates
  // against the simulator's drawn gains at the end of the run, and of the
  // nominal gain 1 (what the gain tracking started from).
  double gain_rms_err = 0, gain_rms_err_nominal = 0;
};

// Runs one trial. Throws std::runtime_error for a world without free space.
TrialResult RunTrial(const sim::World& world, const TrialConfig& cfg);

// The sensor poses of the simulated robot, for LocaliserConfig::ir.sensors.
std::vector<IrSensorPose> SensorPoses(const sim::World& world);

}  // namespace khep::localisation::trial
