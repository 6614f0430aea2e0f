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

#include "beam_map.hpp"
#include "cell_map.hpp"
#include "ir_beam_model.hpp"
#include "ir_response.hpp"
#include "odom_motion_model.hpp"
#include "particle_filter.hpp"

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
      : map_(map), ir_(ir), scan_(ir->Prepare(z)), tries_(tries < 1 ? 1 : (tries > 64 ? 64 : tries)) {}
  Pose Sample(Rng* rng) const;

 private:
  const BeamMap* map_;
  const IrBeamModel* ir_;
  IrBeamModel::Scan scan_;
  int tries_;
};

struct LocaliserConfig {
  FilterParams filter;
  OdomMotionParams motion;
  IrBeamParams ir;
  BeamMapParams beam_map;  // max_range_um is raised to ir.max_range_um if lower
  std::vector<mapping::IrCurvePoint> ir_curve = mapping::IrResponse::RnrSdkWhiteTable();
  // Update gating (AMCL's update_min_d / update_min_a).
  int32_t update_min_trans_um = 2000;
  int32_t update_min_rot_mdeg = 3000;
  // Injected poses: the best-agreeing of this many uniform draws (SIR; 1 =
  // uniform, see ScanGuidedSampler).
  int injection_tries = 16;
  // Known-start cloud: particle count and spread.
  uint32_t start_particles = 500;
  int32_t start_sd_xy_um = 20000;
  int32_t start_sd_theta_mdeg = 10000;
};

class Localiser {
 public:
  // Builds the ray table (about 0.2 s for a 1 x 1.5 m arena at 5 mm).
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

  const Estimate& estimate() const { return estimate_; }
  const ParticleFilter& filter() const { return filter_; }
  const BeamMap& beam_map() const { return *map_; }
  const IrBeamModel& ir_model() const { return *ir_; }
  const ResampleStats& last_resample() const { return last_resample_; }
  uint32_t updates() const { return updates_; }

 private:
  LocaliserConfig cfg_;
  std::unique_ptr<BeamMap> map_;
  std::unique_ptr<IrBeamModel> ir_;
  OdomMotionModel motion_;
  ParticleFilter filter_;
  Estimate estimate_;
  ResampleStats last_resample_;
  bool have_odom_ = false;
  Pose last_odom_;  // odometry at the last correction
  uint32_t updates_ = 0;
  uint32_t min_rot_a32_;
};

}  // namespace khep::localisation
