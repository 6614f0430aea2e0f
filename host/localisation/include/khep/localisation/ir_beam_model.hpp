// Beam model of the Khepera II IR proximity sensors against a known map:
// the measurement model p(z | x, m) the particle filter weights with.
//
// Each reading is turned into a distance through the inverse of the
// hardware sheet's response curve (mapping::IrResponse): a raw value at or
// above the curve's value at max_range_um is a hit at that distance, a lower
// one reads "nothing within range". The expected reading for a particle is a
// ray cast from that sensor's real pose (robot pose composed with the
// sensor's mounting pose) through the BeamMap. Distances are quantised into
// bins of 2^bin_shift um; the model is a table p(measured bin | expected
// bin), built once, with the mixture of Thrun et al., Probabilistic Robotics,
// section 6.3, adapted to a sensor that reports "nothing" instead of a max
// range:
//   obstacle expected at r*:
//     p(d)       = z_hit N(d; r*, sigma(r*)) (binned) + z_rand / bins
//     p(nothing) = z_hit P(N beyond max range) + z_miss
//   nothing expected within range:
//     p(d)       = z_false / bins,   p(nothing) = 1 - z_false
// with z_hit + z_rand + z_miss = 1. sigma(r*) follows the curve: relative
// noise on the raw value divided by the curve's slope at r* (the far end of
// the curve is flat, so far readings are much less precise), combined in
// quadrature with a model term for map and table error, floored at
// sigma_min_um. Log-probabilities are base 2, Q16.16, from integer code.
//
// A particle whose centre is not free space (BeamMap::IsFree) gets
// not_free_log2 added: the robot cannot be inside a wall.
#pragma once

#include <khep/fixed.h>

#include <cstdint>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/particles.hpp"
#include "khep/mapping/ir_response.hpp"

namespace khep::localisation {

// One sensor's mounting pose in the robot frame (x forward, y left).
// A sensor's mounting in the robot frame (x forward, y left, theta its
// axis): khep::PoseFx.
using IrSensorPose = PoseFx;

// The Khepera II's eight proximity sensors in read-out order (0 left side ..
// 5 right side, 6 rear right, 7 rear left). Default: the Webots Khepera2
// column of hardware sheet section 1 (mm, deg: 0 (15, 27) 63, 1 (22, 21) 34,
// 2 (29, 7) 0, 3 (29, -7) 0, 4 (22, -21) -36, 5 (15, -27) -68, 6 (-29, -7)
// 180, 7 (-29, 7) 180): the only column measured off a Khepera II body
// model, and nihakue's notes agree that sensors 0 and 5 do not point at
// 90 deg. khep-sim uses the same column. UNCERTAIN for a given robot.
std::vector<IrSensorPose> KheperaIrSensorPoses();
// Player's default poses (90 / 45 / 0 deg, about 26 mm from the centre),
// the column the sheet lists first; for tests and comparison.
std::vector<IrSensorPose> PlayerIrSensorPoses();

struct IrBeamParams {
  std::vector<IrSensorPose> sensors = KheperaIrSensorPoses();
  int32_t max_range_um = 60000;  // beyond this the curve is too flat to use
  int bin_shift = 10;            // bins of 1.024 mm
  // Mixture weights in parts per thousand.
  int32_t z_hit_pm = 850;   // obstacle seen near where expected
  int32_t z_rand_pm = 50;   // unexplained reading anywhere in range
  int32_t z_miss_pm = 100;  // obstacle expected but not seen (dark, oblique)
  int32_t z_false_pm = 30;  // nothing expected but something read
  // sigma(r*) = max(sigma_min, sqrt(noise(r*)^2 + model^2)), where noise =
  // sqrt((raw_noise_pm / 1000 * signal(r*))^2 + floor_noise_raw^2) /
  // |slope(r*)| and signal(r*) = raw(r*) - the curve's far value (the
  // reflected part). Relative noise acts on the reflected signal. The
  // host's figures, from hardware sheet section 3 (not from khep-sim,
  // which reads the same sheet): per reading 10 % (Michel's 0.9..1.1x; KiKS
  // 10..25 %, so UNCERTAIN), and what the on-line gain (IrGainParams) has
  // not yet taken out of a sensor's gain, which the sheet shows differing
  // "a lot" between sensors (nihakue); 15 % of that left gives 18 %
  // together. The floor adds a few counts whatever the distance (Michel:
  // 0..6 with nothing seen; 6 here). khepd's config file sets both
  // (ir_model: reading_noise_pct, floor_noise_raw).
  int32_t raw_noise_pm = 180;
  int32_t floor_noise_raw = 6;
  int32_t model_sigma_um = 1500;
  int32_t sigma_min_um = 1000;
  q16_16_t not_free_log2 = -(8 << 16);  // 1/256 per update
  // The scan's log-likelihood is multiplied by this (per mille; 1000 = the
  // beams taken as independent). They are not: a sensor's gain error biases
  // every reading it makes, the cone sees the same wall as its neighbour,
  // and successive scans overlap, so the independent product is far too
  // sharp and a global cloud collapses onto the first wall it fits. Raising
  // the likelihood to a power below one is the usual remedy (Thrun et al.,
  // Probabilistic Robotics, section 6.3.4, on dependent beams).
  int32_t weight_pm = 500;
};

class IrBeamModel {
 public:
  static constexpr int kMaxSensors = 16;
  // A reading to leave out (saturated, dead, unknown): it adds nothing to
  // any particle's likelihood.
  static constexpr uint16_t kIgnore = 0xFFFF;
  // One scan: a raw reading per configured sensor, in the same order.
  struct Input {
    uint16_t raw[kMaxSensors] = {};
    int count = 0;
  };

  // map must outlive the model. Throws std::invalid_argument for bad
  // parameters (mixture weights not summing to 1000, no sensors, ...).
  // map may be null for a model used only through its table (MeasuredBin,
  // ExpectedBin, LogProb, SigmaUm: SLAM casts its own rays through each
  // particle's map); the calls that cast rays (LogLikelihood,
  // PoseLogLikelihood, Evaluate) need a map.
  IrBeamModel(const BeamMap* map, const mapping::IrResponse& curve, const IrBeamParams& params);

  // Per-particle log2 p(z | x_i) into out[0..n). Returns the best value any
  // pose could score for this reading (the sum over beams of each row's
  // maximum): the filter's augmented-MCL statistics use likelihoods relative
  // to it. Readings beyond count, and kIgnore readings, are left out.
  q16_16_t LogLikelihood(const Input& z, const ParticleSet& ps, q16_16_t* out) const;
  // The same for one pose (the scan-guided injection sampler's test).
  q16_16_t PoseLogLikelihood(const Input& z, const Pose& x) const;
  // How far below the best attainable value (above) a pose at the true
  // position typically scores for this reading, bits Q16.16, >= 0: the sum
  // over beams of the row's expected shortfall (ShortfallLog2). A hit read
  // with the model's own noise costs about half a nat against the peak; a
  // reading of "nothing" costs almost nothing. The filter's augmented-MCL
  // averages add it back, so a scan with more walls in view does not look
  // like being lost.
  q16_16_t TypicalShortfall(const Input& z) const;
  // Expected shortfall of measured bin m: E over readings z ~ p(. | e = m)
  // of row_max(z) - log2 p(z | m), Q16.16 bits.
  q16_16_t ShortfallLog2(int measured) const { return shortfall_[static_cast<size_t>(measured)]; }
  // The best log2 p(measured | e) over expected bins e, Q16.16.
  q16_16_t RowMaxLog2(int measured) const { return row_max_[static_cast<size_t>(measured)]; }

  // The pieces, exposed for tests.
  int bins() const { return bins_; }        // bin index bins() == "nothing"
  int MeasuredBin(uint16_t raw) const;      // reading -> bin
  int ExpectedBin(int32_t range_um) const;  // ray length (or kNoHit) -> bin
  q16_16_t LogProb(int measured, int expected) const {
    return table_[static_cast<size_t>(measured) * static_cast<size_t>(bins_ + 1) +
                  static_cast<size_t>(expected)];
  }
  int32_t SigmaUm(int expected_bin) const { return sigma_um_[static_cast<size_t>(expected_bin)]; }
  const IrBeamParams& params() const { return p_; }
  const mapping::IrResponse& curve() const { return curve_; }

  // One reading's table rows and the sensor offsets, prepared once per scan
  // (LogLikelihood does this; the injection sampler tests many poses on one).
  struct Scan {
    const q16_16_t* rows[kMaxSensors];
    int32_t ox[kMaxSensors], oy[kMaxSensors];
    uint32_t heading[kMaxSensors];
    int count = 0;
    bool offsets = false;
    q16_16_t best = 0;
  };
  Scan Prepare(const Input& z) const;
  q16_16_t Evaluate(const Scan& s, int32_t x, int32_t y, uint32_t t) const {
    const q16_16_t beams = EvaluateBeams(s, x, y, t);
    return (map_->IsFree(x, y) ? 0 : p_.not_free_log2) +
           static_cast<q16_16_t>((static_cast<int64_t>(beams) * weight_q16_) >> 16);
  }

 private:
  q16_16_t EvaluateBeams(const Scan& s, int32_t x, int32_t y, uint32_t t) const {
    q16_16_t ll = 0;
    const int shift = p_.bin_shift;
    const int32_t max_range = p_.max_range_um;
    if (s.offsets) {
      const int64_t c = cos_q14_[t >> 20], sn = sin_q14_[t >> 20];
      for (int j = 0; j < s.count; j++) {
        const int32_t sx = x + static_cast<int32_t>((c * s.ox[j] - sn * s.oy[j]) >> 14);
        const int32_t sy = y + static_cast<int32_t>((sn * s.ox[j] + c * s.oy[j]) >> 14);
        const int32_t r = map_->Range(sx, sy, t + s.heading[j]);
        ll += s.rows[j][r >= max_range ? bins_ : r >> shift];
      }
    } else {
      for (int j = 0; j < s.count; j++) {
        const int32_t r = map_->Range(x, y, t + s.heading[j]);
        ll += s.rows[j][r >= max_range ? bins_ : r >> shift];
      }
    }
    return ll;
  }
  void BuildTable();

  const BeamMap* map_;
  mapping::IrResponse curve_;
  IrBeamParams p_;
  int bins_;
  int64_t weight_q16_;                      // weight_pm as Q16.16
  int32_t raw_at_max_;                      // raw values below this read "nothing"
  std::vector<int32_t> sigma_um_;           // per expected bin
  std::vector<q16_16_t> table_;             // [measured][expected], (bins+1)^2
  std::vector<q16_16_t> row_max_;           // per measured bin
  std::vector<q16_16_t> shortfall_;         // per bin, see ShortfallLog2
  std::vector<int16_t> cos_q14_, sin_q14_;  // 4096-step heading tables
};

}  // namespace khep::localisation
