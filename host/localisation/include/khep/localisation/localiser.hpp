// IR Monte Carlo localisation on a known map: what the app (khepd) calls.
//
// Wires the generic ParticleFilter to the odometry motion model, the IR beam
// model and a BeamMap built from the map, and gates updates on motion the
// way AMCL does: the filter runs (predict, correct, resample) only once the
// odometry has moved update_min_trans_um or turned update_min_rot_mdeg since
// its last run; samples in between are skipped, and the next run predicts
// over the whole accumulated motion, so none is lost. A robot standing still
// therefore does not grow overconfident on repeated identical readings.
//
// Typical use, once per TELEMETRY frame:
//   Localiser loc(cell_map, config);          // startup; may throw
//   loc.StartAt(pose) or loc.StartGlobal();   // known start / unknown start
//   if (loc.Update(t_ms, odom_pose, ir_raw, 8)) {
//     const Estimate& e = loc.estimate();     // pose, covariance, confident
//   }
// Plain structs in, an Estimate out; robot time in ms; integer only.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/ir_calibration.hpp"
#include "khep/localisation/lamp_model.hpp"
#include "khep/localisation/odom_calibration.hpp"
#include "khep/localisation/odom_motion_model.hpp"
#include "khep/localisation/particle_filter.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/mapping/ir_response.hpp"

namespace khep::localisation {

// Augmented-MCL injection guided by the current scan (sensor resetting,
// Lenser and Veloso, "Sensor resetting localization for poorly modelled
// mobile robots", ICRA 2000, done by sampling importance resampling): each
// injected pose is one of `tries` poses uniform over free space, drawn in
// proportion to its likelihood for the scan. A uniform pose lands within
// 2 cm and 10 deg of a lost robot about once in 2 * 10^4 draws in a 1 m^2
// arena; weighting by the scan puts the few that agree with it first.
// tries == 1 is plain uniform injection (AMCL's). Integer only.
class ScanGuidedSampler {
 public:
  ScanGuidedSampler(const BeamMap* map, const IrBeamModel* ir, const IrBeamModel::Input& z,
                    int tries)
      : map_(map),
        ir_(ir),
        scan_(ir->Prepare(z)),
        tries_(tries < 1 ? 1 : (tries > 64 ? 64 : tries)) {}
  Pose Sample(Rng* rng) const;
  // The same with the candidates drawn around c (BeamMap::SampleNear).
  Pose SampleNear(const Pose& c, int32_t sd_xy_um, int64_t sd_theta_urad, Rng* rng) const;

 private:
  template <class Draw>
  Pose Pick(Draw draw, Rng* rng) const;
  const BeamMap* map_;
  const IrBeamModel* ir_;
  IrBeamModel::Scan scan_;
  int tries_;
};

// Per-sensor far-field floor and saturation (hardware sheet section 3: with
// nothing in range one sensor reads 0..68, another 136..164, and values
// drift from day to day; the response curve assumes a floor of about 80).
// A sensor whose floor sits above the curve's value at max range would
// read "wall at 45 mm" for ever. So each sensor's floor is estimated on
// line and every reading is shifted by (curve far value - floor) before the
// beam model sees it:
//  - a lower envelope: a reading below the floor pulls it down by a
//    quarter of the difference (at least fall_q8 / 256 counts), one above
//    lifts it by rise_q8 / 256 (or 1 / 2^ema_shift of the difference, if
//    less); a sensor sees nothing often enough that the envelope sits near
//    its floor, a little below it;
//  - confident with an obstacle in view: no rise (falls as above);
//  - a reading more than rise_window_raw above a settled floor: no rise,
//    confident or not. The floor noise is a few counts (5 in khep-sim,
//    section 3), so such a reading is an obstacle; without this a robot
//    driving along a wall while not confident lifted the wall-facing
//    sensor's floor by 0.375 counts per update (about 190 counts per metre)
//    until the wall read as open floor and the estimate slid away from it.
//    A floor is settled once settle_readings readings have come within
//    rise_window_raw of it (a first reading of 0, before the sensor's first
//    refresh, must still be able to climb to the real floor).
// (So the floor only ever rises slowly: a confident but wrong estimate that
// expects open space beside a wall must not teach the sensor that the wall
// is floor.)
// The first readings seed the floors (capped at max_raw): a sensor that
// starts beside a wall is then blind to it until it has seen open space
// once, which is better than reading a phantom wall at 45 mm while a
// global start is still looking for the robot. Only updates that run the
// filter (motion-gated) move the floors after that, so a robot parked
// beside a wall does not learn the wall as floor. Readings at
// or above saturated_raw are left out (IrBeamModel::kIgnore): near contact
// the value says little about the distance and depends most on the gain.
struct IrFloorParams {
  bool enabled = true;
  int32_t saturated_raw = 1000;
  int32_t initial_raw = 80;  // floor of a sensor with no reading yet
  int32_t max_raw = 300;     // floors are clamped to [0, max_raw]
  int32_t clear_um = 110000;
  int ema_shift = 3;
  int32_t rise_q8 = 96;
  int32_t rise_window_raw = 30;  // UNCERTAIN: 5 x the sheet's 0..6 counts of floor noise
  int settle_readings = 8;
  int32_t fall_q8 = 256;
};

// Per-sensor gain (hardware sheet section 3: the nihakue data show sensors
// of one robot differing "a lot"; the sheet gives no spread, so the bounds
// below are wide, 0.625..1.5). A gain off by 15 % moves a wall read at 30 mm by a few mm, and the
// bias differs between sensors, so it turns the estimate's heading. While
// the estimate is confident, each sensor whose ray (the cone-weighted table)
// hits a wall within max_range_um, where the expected reflected signal
// (curve value - far value) is at least min_signal_raw, compares the
// reflected part of its reading (raw - floor) with that expectation; the
// ratio (clamped to [min_q8, max_q8] / 256) moves the gain estimate by
// 1 / 2^shift of the difference. Readings are then divided by the gain
// (Calibrated). The 10 % reading noise averages out over 2^shift updates;
// a pose error biases single ratios both ways as the robot moves along walls,
// so only close walls (a steep curve: a mm matters less than 10 % noise) and
// a slow average. Chosen on held-out seeds 101..110 (khep-loc-eval, known
// start, heading RMSE): off 14.16 deg (one seed diverged), 6 / 40 mm 14.04
// (another diverged), 8 / 40 mm 3.00, 8 / 30 mm 2.94, 10 / 30 mm 2.90.
struct IrGainParams {
  bool enabled = true;
  int32_t max_range_um = 30000;
  int32_t min_signal_raw = 120;
  int shift = 10;
  int32_t min_q8 = 160;  // 0.625
  int32_t max_q8 = 384;  // 1.5
};

struct LocaliserConfig {
  // The filter, with at least 300 particles while tracking: a cloud at the
  // KLD minimum of 100 sits in one or two bins and cannot cover the few
  // millimetres of bias that sensor gain errors leave.
  FilterParams filter = [] {
    FilterParams f;
    f.n_min = 300;
    return f;
  }();
  OdomMotionParams motion;
  // Online heading calibration of the odometry (odom_calibration.hpp): the
  // motion model sees the odometry re-integrated with the fitted turn
  // scale and drift. Off: it sees the odometry poses as given.
  OdomCalibrationParams odom_calibration;
  // motion.alpha1 covers a wheel base a few per cent off the nominal (a
  // systematic error, OdomMotionParams). The fit's turn scale has a
  // standard deviation of about sigma / sqrt(I), with sigma the anchors'
  // heading noise (about 2 deg, 0.035 rad) and I the sum of the squared
  // turns of its equations (one turn on the spot: 39.5 rad^2). Once I
  // exceeds calibrated_turn_rad2 (12 rad^2: the fit within 1 %, half of
  // what alpha1 covers), alpha1 falls as 1 / I (as that variance) down to
  // calibrated_alpha1, which covers the sheet's slip (about 2 deg per turn)
  // and a fit 1 % off.
  int32_t calibrated_turn_rad2 = 12;
  q16_16_t calibrated_alpha1 = 1311;  // 0.02
  // The distance fit's anchors count as pinned in a sensor's direction when
  // its ray (the table's) meets a wall within pin_range_um of the sensor:
  // the beam model's range (rnr-sdk table: 450 counts at 20 mm, 190 at 40,
  // 125 at 60; the far value 80), where a reading still moves by a few
  // counts per millimetre.
  int32_t pin_range_um = 60000;
  IrBeamParams ir;
  // The ray table, with rnr-sdk's 30 deg cone (BeamMapParams) sampled by 5
  // rays (odd, so one is on the axis; more cost build time, not update
  // time); max_range_um is raised to ir.max_range_um if lower.
  BeamMapParams beam_map = [] {
    BeamMapParams b;
    b.cone_rays = 5;
    return b;
  }();
  std::vector<mapping::IrCurvePoint> ir_curve = mapping::IrResponse::RnrSdkWhiteTable();
  IrFloorParams ir_floor;
  IrGainParams ir_gain;
  // Each sensor's response as `khepd calibrate` fitted it (ir_calibration.hpp),
  // one entry per sensor of ir.sensors, or empty: none. Given, the floors
  // start at the calibrated values, settled, and every reading goes
  // through its sensor's shape table before the on-line gain (which then
  // starts at 1 and tracks what changed since the calibration).
  std::vector<IrSensorCalibration> ir_calibration;
  // The lamps as landmarks (lamp_model.hpp; SetLamps). Its sensors are the
  // IR sensors' mountings (ir.sensors), whatever lamp.sensors says.
  LampModelParams lamp;
  // The estimate is reported confident only after the filter's own test
  // (ParticleFilter::ComputeEstimate) has held for this many updates in a
  // row without an injection (about 10 cm or 150 deg of motion): a cloud
  // that has just gathered after a global start or a kidnap, or just jumped
  // to another cluster, has not yet been checked against the next walls.
  // A known start (StartAt) counts as settled.
  uint32_t confident_after_updates = 50;
  // Update gating (AMCL's update_min_d / update_min_a).
  int32_t update_min_trans_um = 2000;
  int32_t update_min_rot_mdeg = 3000;
  // Injected poses: one of this many uniform draws, picked in proportion to
  // its likelihood for the scan (SIR; 1 = uniform, see ScanGuidedSampler).
  // While a global start gathers, many: the cloud must find the robot.
  // Later (augmented MCL after a drop), few: most drops are a slightly
  // biased cloud meeting a corner, and strongly guided poses would take
  // the estimate away from a cloud that was right.
  // The very first gathering after StartGlobal, with no cloud to disturb
  // yet, draws from the most: it decides how soon the robot is found
  // (held-out seeds 101..110: 8 of 10 within 60 s with 16 tries, 10 of 10
  // with 64). A lost filter's search keeps global_injection_tries, since a
  // strongly guided pose there can win before the next walls test it.
  int injection_tries = 4;
  int global_injection_tries = 16;
  int start_injection_tries = 64;
  // Inject only when the scan can tell places apart: while no sensor reads
  // scan_seen_counts or more above the far end of the response curve (open
  // floor, beyond the IR's reach), the filter neither injects nor decides
  // it is lost (ParticleFilter::SetScanInformative). Off by default, so the
  // recorded particle hash (test_amcl_hash) follows the plain path; khepd
  // turns it on.
  bool gate_injection_on_scan = false;
  int32_t scan_seen_counts = 25;
  // Known-start cloud: particle count and spread.
  uint32_t start_particles = 500;
  int32_t start_sd_xy_um = 20000;
  int32_t start_sd_theta_mdeg = 10000;
};

class Localiser {
 public:
  // Builds the ray table (about 0.4 s and 4.6 MB for iar2016, 175 x 102
  // cells at 10 mm, with the 5-ray cone; 0.13 s with a single ray).
  // Throws std::invalid_argument for a bad map or configuration.
  Localiser(const mapping::CellMap& map, const LocaliserConfig& config);

  // Known start: a Gaussian cloud around pose (map frame).
  void StartAt(const Pose& pose);
  // Unknown start: n_max particles uniform over free space.
  void StartGlobal();

  // One sample: robot time, the odometry pose (odometry frame, integrated
  // by the firmware or the host), and raw IR readings in the configured
  // sensor order. The first call only records the odometry. Returns true if
  // the filter ran a correction (the estimate then changed).
  bool Update(uint32_t t_ms, const Pose& odom, const uint16_t* ir_raw, int n_ir);

  // Sensors the caller no longer believes (bit j: sensor j; khepd's IR
  // health monitor): their readings are left out of the correction, as a
  // saturated one is, and their floor and gain estimates stay as they are.
  // 0 (the default) changes nothing.
  void SetIgnoredSensors(uint32_t mask) { ignored_mask_ = mask; }
  uint32_t ignored_sensors() const { return ignored_mask_; }

  // Lamps as landmarks (lamp_model.hpp): the lamps whose place in the map
  // is known, with its spread. Empty (the default) turns the lamp update
  // off, so a run before any lamp is known is the same as without it.
  void SetLamps(const std::vector<LampLandmark>& lamps) { lamp_->SetLamps(lamps); }
  // One ambient sample (raw readings in sensor order, 10 Hz): the sensors'
  // dark levels follow it and, when lamps are set and the filter has run a
  // correction since the last lamp update (so a robot standing still does
  // not grow sure of itself on one view), the particles are weighted by the
  // lamp likelihood. The augmented-MCL averages are left as they are (their
  // scale is the IR scan's). Returns true when the weights changed.
  bool UpdateLamps(const uint16_t* ambient_raw, int n);
  uint32_t lamp_updates() const { return lamp_updates_; }
  const LampModel& lamp_model() const { return *lamp_; }

  const Estimate& estimate() const { return estimate_; }
  const ParticleFilter& filter() const { return filter_; }
  const BeamMap& beam_map() const { return *map_; }
  const IrBeamModel& ir_model() const { return *ir_; }
  const ResampleStats& last_resample() const { return last_resample_; }
  const OdomCalibration& odom_calibration() const { return calibration_; }
  // The motion model in use (its alpha1 follows the calibration).
  const OdomMotionModel& motion_model() const { return motion_; }
  uint32_t updates() const { return updates_; }
  // Sensor j's current floor estimate, raw counts * 256 (IrFloorParams).
  int32_t ir_floor_q8(int j) const { return floor_q8_[j]; }
  // Sensor j's gain estimate, Q16.16 (65536 = nominal; IrGainParams).
  int32_t ir_gain_q16(int j) const { return gain_q16_[j]; }

 private:
  LocaliserConfig cfg_;
  mapping::IrResponse curve_;
  std::unique_ptr<BeamMap> map_;
  std::unique_ptr<IrBeamModel> ir_;
  OdomMotionModel motion_;
  ParticleFilter filter_;
  Estimate estimate_;
  ResampleStats last_resample_;
  bool have_odom_ = false;
  Pose last_odom_;  // odometry at the last correction
  OdomCalibration calibration_;
  Pose calibrated_odom_;  // the odometry re-integrated by calibration_
  uint32_t updates_ = 0;
  uint32_t min_rot_a32_;
  int32_t far_raw_;  // the curve's value with nothing in range
  int32_t floor_q8_[IrBeamModel::kMaxSensors];
  int32_t gain_q16_[IrBeamModel::kMaxSensors];
  int floor_near_[IrBeamModel::kMaxSensors] = {};  // readings near the floor, up to settle_readings
  bool floors_seeded_ = false;
  bool global_start_ = false;  // StartGlobal's search has not gathered yet
  uint32_t settled_ = 0;       // consecutive updates confident by the filter's test
  uint32_t ignored_mask_ = 0;  // SetIgnoredSensors

  std::vector<IrShapeTable> shape_;  // per sensor, when ir_calibration is given
  std::unique_ptr<LampModel> lamp_;
  AmbientDarkLevels dark_;
  uint32_t lamp_updates_ = 0;
  uint32_t lamp_seen_update_ = UINT32_MAX;  // updates_ at the last lamp update
  std::vector<q16_16_t> lamp_ll_;           // per particle, UpdateLamps' scratch
  uint16_t Calibrated(int j, uint16_t raw) const;
  // The directions (CalibrationAnchor::pinned) in which the map pins a
  // pose: the sensors whose rays meet a wall within pin_range_um.
  uint16_t PinnedDirections(const Pose& at) const;
  // Reflected counts (raw - floor, Q8) as the reference curve's signal.
  int32_t ReferenceQ8(int j, int32_t reflected_q8) const;
  void TrackFloors(const uint16_t* ir_raw, int n);
};

}  // namespace khep::localisation
