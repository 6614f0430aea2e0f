// SLAM for the Khepera II's eight IR proximity sensors: a Rao-Blackwellised
// particle filter whose particles each carry a pose and an occupancy grid.
//
// The joint posterior over the path and the map factors into the path's
// (sampled by particles) and, per particle, the map's given that path (an
// occupancy grid built from the particle's own poses): Murphy, "Bayesian map
// learning in dynamic environments", NIPS 1999; Montemerlo et al.,
// FastSLAM, AAAI 2002. Per update:
//   1. proposal: every particle moves by one noisy sample of the odometry
//      (localisation's odometry motion model: the host's figures, not the
//      simulator's) after its own odometry errors (a heading drift per
//      metre, a turn scale) are applied, so the particles that survive
//      carry the robot's calibration. Optionally (match_levels > 0) it then
//      climbs to the pose where the scan fits its own map best, under a
//      Gaussian prior about the sample: GMapping's improved proposal
//      (Grisetti, Stachniss and Burgard, IEEE T-RO 23(1), 2007) in its
//      simplest form; off by default, as it measured worse (README.md);
//   2. weight: the scan's likelihood on the particle's map before this scan
//      is folded in (the beams' log-likelihood scaled by scan_weight_pm, as
//      they are correlated). Endpoint model by default: each reading's hit
//      point against the nearest wall cell near it; or the beam model's
//      ray cast through the grid with localisation's table. A cell never
//      observed is not a wall, and a reading that falls where nothing was
//      observed scores alike for every particle: with nothing mapped in
//      view the weights do not change;
//   3. map: the scan is folded into every particle's grid from its pose
//      (the mapper's IR inverse model and a cleared footprint);
//   4. resample (low variance) only when the effective sample size falls
//      below resample_ess_pm of the count: resampling at every update
//      would throw away the hypotheses a loop closure needs.
// Experimental: host/slam/README.md has its figures, worse than dead
// reckoning in the simulator so far.
// Updates run only after update_travel_um or update_turn_mdeg of odometry
// motion, so a robot standing still does not drive its cells to the clamp.
//
// Per-particle grids share their tiles copy on write (occupancy_grid.hpp):
// a resampled copy costs tile pointers, and memory grows with the tiles
// the particles' paths have made differ, not with the particle count.
//
// Integer in every update (micrometres, angle32 headings, Q16.16 base-2
// log-weights) with a seeded xoshiro128** (localisation's Rng): the same
// inputs give bit-identical particles and maps on x86-64 and on m68k
// (tests/host/slam/test_slam_hash under qemu-m68k).
#pragma once

#include <khep/fixed.h>

#include <cstdint>
#include <vector>

#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/odom_motion_model.hpp"
#include "khep/localisation/particles.hpp"
#include "khep/localisation/rng.hpp"
#include "khep/mapping/ir_inverse_model.hpp"
#include "khep/mapping/ir_response.hpp"
#include "khep/mapping/occupancy_grid.hpp"
#include "khep/pose.hpp"

namespace khep::slam {

struct SlamParams {
  // GMapping's default is 30; here 100 measured better where walls are
  // near (iar2016 with the explorer: ATE 115 and 107 mm against 300 and
  // 298 over two sets of four tuning seeds), no better in the open
  // (README.md), at about 1.6 ms per update. Memory is shared tiles.
  uint32_t particles = 100;
  uint64_t seed = 1;
  int32_t resolution_um = 5000;  // the grid of every particle
  // An update (motion, weight, map) after this much odometry motion.
  int32_t update_travel_um = 5000;
  int32_t update_turn_mdeg = 5000;
  // The proposal's odometry noise: the hardware sheet's odometry spread
  // (wheel base and encoder scale within a few per cent, 3 mm per sqrt(m)
  // of slip), tighter than the localiser's. AMCL's noise may be generous,
  // as the known map pins its cloud at every update; here the map is the
  // particles' own, and a cloud spread wider than the odometry errs is
  // pinned by nothing. Per update: rotation sd 10 % of the turn (alpha1
  // 0.01), 3.5 mrad per 5 mm driven (alpha2 0.5 rad^2/m^2), translation
  // 5 % (alpha3 0.0025). UNCERTAIN for a given robot.
  localisation::OdomMotionParams motion = [] {
    localisation::OdomMotionParams m;
    m.alpha1 = 655;
    m.alpha2 = 32768;
    m.alpha3 = 164;
    return m;
  }();
  // Each particle also carries its own odometry errors, so the filter
  // learns them: a heading drift per metre driven (a differential encoder
  // scale error: the hardware sheet's wheels differ by up to a few per
  // cent, and 2.6 % over a 53 mm wheel base turns the robot 0.49 rad per
  // metre of straight driving) and a turn scale error (a wheel base off the
  // nominal). Drawn at the start from N(0, sd), particle 0 keeping none,
  // then random-walking by walk_* per update. UNCERTAIN; 0 switches off.
  int32_t drift_sd_urad_per_m = 250000;
  int32_t turn_scale_sd_ppm = 20000;
  int32_t drift_walk_urad_per_m = 2000;
  int32_t turn_scale_walk_ppm = 200;
  // Sensor poses, mixture and noise (localisation's defaults; khepd sets
  // them from its ir_model configuration). Its weight_pm is not used: see
  // scan_weight_pm.
  localisation::IrBeamParams beam;
  // The scan's log-likelihood is multiplied by this (per mille). Far below
  // the localiser's 500: an update comes every 5 mm, so a scan re-reads
  // almost the walls the last one read, and the map it is scored on is the
  // particle's own, quantised to its cells. At 500 the small differences
  // that quantisation makes between particles summed over hundreds of
  // updates into resamplings that kept a particle at random, well before a
  // loop could close. Measured (README.md): on W-SLAM-IR's circle with
  // only the drift hypotheses, 50 closes the loop (4 mm at the end), 200
  // does not (186 mm); on khep-sim's iar2016 wander logs 50 beats 500 and
  // 100.
  int32_t scan_weight_pm = 50;
  mapping::IrInverseParams inverse;  // the map update (mapper's defaults)
  mapping::LogOddsParams log_odds;
  // Disc cleared under the robot at every update (inside the 35 mm body).
  int32_t footprint_um = 30000;
  // The forward model's wall: a cell above this probability, per mille.
  int32_t wall_p_pm = 600;
  // Rays cast over the sensor's cone for the expected range (odd: one on
  // the axis). The inverse model marks hits only over +-5 deg (its hit
  // cone) at the reading's distance; +-7.5 deg finds them again from a
  // pose a few degrees off.
  int cone_rays = 3;
  int32_t cone_half_mdeg = 7500;
  // The proposal's scan match: 0 levels switches it off. Off by default:
  // on khep-sim's wander logs it made the estimate worse (host/slam/README.md).
  int match_levels = 0;
  int32_t match_step_um = 2000;
  int32_t match_step_mdeg = 2000;
  int match_max_steps = 4;  // accepted steps per level
  // The match maximises the scan's weighted log-likelihood plus a Gaussian
  // prior about the sampled pose with these deviations: without it a scan
  // that pins one direction (a wall beside the robot) lets quantisation
  // noise walk the other two, and the map follows the pose.
  int32_t match_prior_sd_um = 1500;
  int32_t match_prior_sd_mdeg = 1500;
  // Resample when ESS < resample_ess_pm / 1000 of the particles.
  int32_t resample_ess_pm = 500;
  // The forward model. Endpoint (a likelihood field, Thrun et al.,
  // Probabilistic Robotics 6.4): a reading's hit point is scored by its
  // distance to the nearest wall cell within endpoint_window_um, with a
  // Gaussian of the beam model's sigma at that range (at least
  // endpoint_sigma_min_um) mixed with z_rand; a window of cells never
  // observed scores as a hit one sigma off; "nothing" read where a wall
  // lies within the inverse model's reliable range on the axis costs
  // z_miss. Beam: the ray cast of the beam model (below).
  bool endpoint_model = true;
  int32_t endpoint_window_um = 10000;
  int32_t endpoint_sigma_min_um = 2000;
};

// The filter's state after an update. Poses in the map frame.
struct SlamEstimate {
  localisation::Pose best;  // the particle of highest weight (its map is best_map())
  localisation::Pose mean;  // weighted mean (heading: about the best's)
  int64_t cov_xx_um2 = 0, cov_yy_um2 = 0, cov_xy_um2 = 0;
  int64_t var_theta_urad2 = 0;
  uint32_t best_index = 0;
  uint32_t ess = 0;  // effective sample size before any resampling
  // sqrt(cov_xx + cov_yy): how far the particles disagree, micrometres.
  int32_t spread_um = 0;
};

class RbpfSlam {
 public:
  // curve: the IR response the readings are referred to (raw value ->
  // distance). Throws std::invalid_argument for bad parameters.
  RbpfSlam(const SlamParams& params, const mapping::IrResponse& curve);

  // Every particle at pose (map frame), with an empty map. The next Update
  // takes its odometry as the reference and folds in its scan.
  void Start(const localisation::Pose& pose);

  // One TELEMETRY: the odometry pose (odometry frame, any origin), count
  // readings on the response curve's floor (the sensors of beam.sensors,
  // in order), sensors whose bit is set in ignored_mask left out.
  // Returns true when an update ran.
  bool Update(const localisation::Pose& odom, const uint16_t* ir_ref, int count,
              uint8_t ignored_mask);

  const SlamParams& params() const { return p_; }
  const SlamEstimate& estimate() const { return est_; }
  const localisation::ParticleSet& particles() const { return ps_; }
  // Particle i's odometry errors (see SlamParams).
  int32_t drift_urad_per_m(size_t i) const { return drift_urad_per_m_[i]; }
  int32_t turn_scale_ppm(size_t i) const { return turn_scale_ppm_[i]; }
  const mapping::OccupancyGrid& map(size_t i) const { return maps_[i]; }
  const mapping::OccupancyGrid& best_map() const { return maps_[est_.best_index]; }
  // Particle i's map, writable: a test's hand-set map, or a prior.
  mapping::OccupancyGrid* mutable_map(size_t i) { return &maps_[i]; }
  uint64_t updates() const { return updates_; }
  uint64_t resamples() const { return resamples_; }
  // Bytes of the distinct tiles all particles hold together.
  size_t distinct_tile_bytes() const;
  // FNV-1a 64 of every particle's pose and weight, the generator's state
  // and every map's content (bit-exactness tests).
  uint64_t Hash() const;

  // The pieces, for tests: the expected range of a beam from sensor pose
  // (x, y, heading) through map i (kNoHit beyond the beam model's range),
  // and the scan's log2-likelihood of pose x on map i (before weighting).
  // A beam whose cone meets a cell never observed before any wall says
  // nothing about the pose unless its reading is nearer than that cell
  // (then the map's free space contradicts it): it scores the row's best
  // less its typical shortfall, the same for every particle. Scoring it as
  // "nothing expected" instead favoured, at every update, the particles
  // that turned their sensors onto walls already mapped, and the heading
  // drifted by degrees per second.
  static constexpr int32_t kNoHit = INT32_MAX;
  int32_t ExpectedRange(size_t i, int32_t x_um, int32_t y_um, uint32_t heading) const;
  q16_16_t ScanLog2(size_t i, const localisation::Pose& x) const;

 private:
  struct Beam {
    int32_t ox_um, oy_um;  // sensor offset, robot frame
    uint32_t heading;      // sensor axis, robot frame
    int measured;          // the beam model's measured bin
    uint16_t raw;
    int32_t distance_um;  // the reading's range; -1 for "nothing"
    int64_t two_sigma2;   // 2 sigma^2 of the endpoint model, um^2
  };
  // One beam's cast: the nearest wall and the nearest never-observed cell
  // over the cone's rays (kNoHit: none within range).
  struct Seen {
    int32_t wall_um;
    int32_t unknown_um;
  };
  Seen Cast(mapping::OccupancyGrid::Reader* reader, int32_t x_um, int32_t y_um,
            uint32_t heading) const;
  q16_16_t BeamLog2(const Beam& b, const Seen& seen) const;
  q16_16_t EndpointLog2(mapping::OccupancyGrid::Reader* reader, const Beam& b, int32_t sx,
                        int32_t sy, uint32_t heading) const;
  void PrepareScan(const uint16_t* ir_ref, int count, uint8_t ignored_mask);
  bool ScanSeesMap(size_t i, const localisation::Pose& x) const;
  void Match(size_t i);
  q16_16_t MatchPrior(const localisation::Pose& from, const localisation::Pose& to) const;
  void Integrate(mapping::OccupancyGrid* g, const localisation::Pose& x) const;
  void ClearFootprint(mapping::OccupancyGrid* g, const localisation::Pose& x) const;
  void Move(const localisation::Pose& odom);
  void Normalise();
  void ComputeEstimate();
  void Resample();

  SlamParams p_;
  mapping::IrResponse curve_;
  localisation::IrBeamModel beam_;  // table only: the rays are cast here
  localisation::OdomMotionModel motion_;
  localisation::FastSinCos trig_;
  localisation::Rng rng_;
  int16_t wall_log_odds_;
  int32_t raw_at_max_range_;  // readings below this map "nothing within range"
  std::vector<uint32_t> ray_offsets_;
  uint32_t match_step_a32_;
  int64_t weight_q16_;                         // scan_weight_pm as Q16.16
  q16_16_t log2_hit_, log2_rand_, log2_miss_;  // the endpoint model's mixture
  uint32_t update_turn_a32_;

  localisation::ParticleSet ps_;
  std::vector<mapping::OccupancyGrid> maps_;
  std::vector<int32_t> drift_urad_per_m_;  // per particle, see SlamParams
  std::vector<int32_t> turn_scale_ppm_;
  localisation::ParticleSet one_;  // one particle, for the per-particle motion
  std::vector<Beam> scan_;
  bool started_ = false;
  bool have_odom_ = false;
  localisation::Pose last_odom_;
  SlamEstimate est_;
  uint64_t updates_ = 0;
  uint64_t resamples_ = 0;
  // Scratch for the resampler.
  std::vector<uint64_t> cum_;
  localisation::ParticleSet scratch_;
  std::vector<int32_t> scratch_drift_, scratch_scale_;
  // ComputeEstimate's per-particle terms: the normalised weight (Q16) and
  // the offsets from the best particle.
  struct Term {
    int64_t wn, dx, dy, dt;
  };
  std::vector<Term> terms_;
  std::vector<mapping::OccupancyGrid> scratch_maps_;
};

}  // namespace khep::slam
