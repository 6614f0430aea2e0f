// Lamps as landmarks: the likelihood of the eight ambient-light readings
// given a pose and the lamps whose place in the map is known,
// p(z_ambient | x, lamps), for the particle filter's separate lamp update.
//
// The Khepera II's ambient readings come from the same eight sensors as the
// proximity readings (passive mode), so each looks along its IR sensor's
// axis from its mounting pose. A smaller value means more light: darkness
// reads about 450..520 (each sensor differs), full light about 50 (hardware
// sheet section 3). The one measured response is rnr-sdk's table for a 50 W
// lamp facing the sensor: 500 "far away", 450 at 900 mm, 400 at 550 mm, 250
// at 200 mm, 100 at 100 mm, 75 at 75 mm. Taken as a response to irradiance
// (a lamp at distance d gives E ~ 1 / d^2), the table's light counts
// (500 - reading) climb by roughly 35 to 75 counts per doubling of E over
// its whole range, and light from several lamps adds as irradiance:
//
//   E_k(x)     = sum over lamps l in view of g(phi_kl) / (d_kl^2 + sd_l^2)
//                (+ occluded_pm / 1000 of it for a lamp behind a wall)
//   light_k    = C(log2 E_k), the table read in log2 E, linear between its
//                points and its end slopes carried on (to 0 light far away,
//                to full light near)
//   expected_k = dark_k - light_k (dark_k - saturated) / (reference_dark
//                - saturated)
//
// with d_kl the distance from sensor k to lamp l, phi_kl the angle between
// the sensor's axis and the lamp, sd_l the spread of the lamp's place (a lamp
// known to within sd is not taken nearer than sd), and dark_k the sensor's
// own reading in the dark (AmbientDarkLevels, tracked on line). Directivity
// g(phi) = back + (1 - back) max(0, cos phi)^2: UNCERTAIN, the sheet gives
// no angular response; a detector recessed in the shell's window sees
// about the half-space in front, taken narrower than a bare cosine (half at
// 45 deg), and `back` is the light that reaches it from behind, off the
// floor and the walls.
//
// Each reading r_k against expected_k, both censored at saturated (a
// reading in full light says only "at least this bright"), scores
//   p(r) = z_hit N(r; e, sigma(e)) + z_bright U[saturated, e] + z_rand / 1024
// sigma(e) = sqrt(sigma_raw^2 + (relative_pm / 1000 light_e)^2): the sources'
// 3..10 % reading noise plus what the host does not know of the lamp
// (its power, the sensor's gain: a lamp twice as bright is about 75 counts
// brighter near the table's middle). The tails are robust: z_bright covers
// light the model does not know of (a lamp not yet found, room light, a
// reflection), so a reading brighter than expected costs little, while a
// reading darker than expected (a sensor facing away from where the lamp
// should be) costs the most: that is what tells a pose from its mirror.
// z_rand covers anything else. The eight readings share the lamp's power
// and the sensors' gains, so the product over them is raised to weight_pm
// / 1000 (as the IR beam model's weight_pm).
//
// Integer only, deterministic; log-probabilities base 2, Q16.16, like
// IrBeamModel. Visibility (a wall between a place and a lamp) comes from a
// grid of vis_cell_um cells built by SetLamps() by exact ray casts.
#pragma once

#include <khep/fixed.h>

#include <cstdint>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/particles.hpp"

namespace khep::localisation {

// A lamp the robot has found, in the map frame.
struct LampLandmark {
  int32_t x_um = 0;
  int32_t y_um = 0;
  int32_t sd_um = 0;  // standard deviation of its place (per axis)
};

// One point of the lamp response: a sensor facing a lamp at distance_um
// reads light_raw counts brighter than in the dark (reference_dark_raw).
struct LampCurvePoint {
  int32_t distance_um;
  int32_t light_raw;
};

// rnr-sdk's 50 W lamp table (hardware sheet section 3) as light counts
// against the sheet's "far away" of 500: (75 mm, 425), (100, 400), (200,
// 250), (550, 100), (900, 50). UNCERTAIN: one lamp, one sensor.
std::vector<LampCurvePoint> RnrSdkLampTable();

struct LampModelParams {
  // The ambient sensors' mountings: the IR sensors' (the same parts).
  std::vector<IrSensorPose> sensors = KheperaIrSensorPoses();
  std::vector<LampCurvePoint> curve = RnrSdkLampTable();
  int32_t reference_dark_raw = 500;  // the table's "far away"
  // Full light: Michel's simulator floors at 50, Webots at 10; readings at
  // or below this are censored (as bright as the sensor can say).
  int32_t saturated_raw = 50;
  int32_t back_pm = 100;            // directivity behind the sensor (UNCERTAIN)
  int32_t occluded_pm = 200;        // light of a lamp behind a wall (UNCERTAIN:
                                    // walls of a few cm, light over and around them)
  int32_t min_distance_um = 15000;  // nearer than this counts as this
  // Noise: sigma_raw counts (the sources' +-5 % of 500 and Webots' 10 %
  // at the bright end) and relative_pm of the expected light counts (the
  // lamp's unknown power and the sensor's gain).
  int32_t sigma_raw = 15;
  int32_t relative_pm = 300;
  // Mixture, per mille, summing to 1000.
  int32_t z_hit_pm = 800;
  int32_t z_bright_pm = 150;
  int32_t z_rand_pm = 50;
  int32_t weight_pm = 150;         // the eight readings are far from independent
  int32_t vis_cell_um = 20000;     // visibility grid cell
  int32_t max_lamp_sd_um = 60000;  // a lamp known worse than this is left out
};

// Each sensor's reading in the dark (no lamp, room light only): an upper
// envelope of its readings, which rises by a quarter of the way to a
// reading above it and falls by 1/256 of the way to one below it, so it
// settles a little above the sensor's mean dark reading (its noise is a few
// per cent), follows a slow drift and ignores light. Starts at initial_raw;
// readings below floor_raw (light) never pull it down below floor_raw.
class AmbientDarkLevels {
 public:
  explicit AmbientDarkLevels(int32_t initial_raw = 500, int32_t floor_raw = 450);
  void Update(const uint16_t* raw, int n);
  int32_t dark_raw(int k) const;

 private:
  int32_t floor_q8_;
  int32_t initial_q8_;
  int32_t q8_[IrBeamModel::kMaxSensors];
};

class LampModel {
 public:
  static constexpr int kMaxLamps = 8;
  static constexpr int kMaxSensors = IrBeamModel::kMaxSensors;
  static constexpr uint16_t kIgnore = IrBeamModel::kIgnore;
  struct Input {
    uint16_t raw[kMaxSensors] = {};  // ambient readings (kIgnore: left out)
    int32_t dark[kMaxSensors] = {};  // each sensor's dark level, counts
    int count = 0;
  };

  // map must outlive the model. Throws std::invalid_argument for bad
  // parameters (mixture not summing to 1000, a curve that does not climb
  // as the lamp comes nearer, no sensors, ...).
  LampModel(const BeamMap* map, const LampModelParams& params);

  // The lamps to score against (at most kMaxLamps; those with sd_um above
  // max_lamp_sd_um are left out). Rebuilds the visibility grid when the
  // list differs from the last one. Returns the number of lamps in use.
  int SetLamps(const std::vector<LampLandmark>& lamps);
  int lamp_count() const { return static_cast<int>(lamps_.size()); }
  const std::vector<LampLandmark>& lamps() const { return lamps_; }

  // Per-particle log2 p(z | x_i) (Q16.16, weighted) into out[0..n); returns
  // the largest. With no lamps every particle scores the same.
  q16_16_t LogLikelihood(const Input& z, const ParticleSet& ps, q16_16_t* out) const;
  q16_16_t PoseLogLikelihood(const Input& z, const Pose& x) const;

  // The pieces, for tests: the reading sensor k is expected to show at a
  // pose (dark level dark_raw), and the light counts of the curve at
  // irradiance as a distance straight ahead.
  int32_t ExpectedRaw(const Pose& x, int k, int32_t dark_raw) const;
  int32_t LightAtDistance(int32_t distance_um) const;
  bool Visible(int lamp, int32_t x_um, int32_t y_um) const;
  const LampModelParams& params() const { return p_; }

 private:
  // Irradiance at a sensor at (x, y) whose axis has cos, sin c, s (Q14):
  // a lamp straight ahead at 1 m gives 1000; `visible` bit l: lamp l in view.
  int64_t Irradiance(int32_t x, int32_t y, int64_t c, int64_t s, uint8_t visible) const;
  int32_t LightFromE(int64_t e) const;
  int32_t ExpectedFromE(int64_t e, int32_t dark) const;
  q16_16_t ScorePose(const Input& z, int32_t x, int32_t y, uint32_t t) const;
  uint8_t VisibleMask(int32_t x_um, int32_t y_um) const;
  void BuildTable();

  const BeamMap* map_;
  LampModelParams p_;
  int64_t weight_q16_;
  std::vector<LampLandmark> lamps_;
  std::vector<int64_t> lamp_sd2_;  // sd_um^2 per lamp
  // The curve in log2 E (Q16.16), nearest last, with light counts.
  std::vector<q16_16_t> curve_log2e_;
  std::vector<int32_t> curve_light_;
  int32_t max_light_;
  // [light bin (16 counts)][residual / 2 + 512]: log2 p(r | light).
  static constexpr int kLightBins = 64;
  static constexpr int kResidualSteps = 1024;
  std::vector<q16_16_t> table_;
  std::vector<int16_t> cos_q14_, sin_q14_;
  int32_t vis_w_ = 0, vis_h_ = 0;
  std::vector<uint8_t> vis_;  // bit l: lamp l in view from the cell
};

}  // namespace khep::localisation
