// Odometry motion model for a differential drive: sample_motion_model_odometry
// of Thrun, Burgard and Fox, Probabilistic Robotics (2005), Table 5.6.
//
// The relative motion between two odometry poses is split into a rotation
// towards the direction of travel (rot1), a translation (trans) and a final
// rotation (rot2); each is perturbed with zero-mean Gaussian noise whose
// STANDARD DEVIATION is
//   sd_rot1  = sqrt(alpha1 rot1^2 + alpha2 trans^2)
//   sd_trans = sqrt(alpha3 trans^2 + alpha4 (rot1^2 + rot2^2))
//   sd_rot2  = sqrt(alpha1 rot2^2 + alpha2 trans^2)
// (the book's sample(b^2) draws with variance b^2; a widely used AMCL passes
// the variance where its sampler expects a standard deviation, which makes
// the noise wrong by a square root: not here, see tests/host/localisation).
// As in AMCL, the rotation noise uses min(|rot|, pi - |rot|), so driving
// backwards is not mistaken for a half-turn, and rot1 is taken as 0 when the
// translation is too short to have a direction.
//
// Units: the alphas are Q16.16 and dimensionless in the book's SI sense
// (alpha2 in rad^2/m^2, alpha4 in m^2/rad^2); because 1 rad / 1 m ==
// 1 urad / 1 um the variances are computed directly in urad^2 and um^2.
// All integer; one update costs three normal draws per particle.
#pragma once

#include <khep/fixed.h>

#include <cstdint>

#include "khep/localisation/particles.hpp"
#include "khep/localisation/rng.hpp"

namespace khep::localisation {

struct OdomMotionParams {
  // Q16.16, each in [0, 4] (larger values are clamped). UNCERTAIN defaults
  // for a Khepera II on a smooth floor; tune per robot. They cover the
  // spread of hardware sheet sections 1-2 as khep-sim draws it: a wheel
  // base 2 % off turns every rotation by 2 % (sd 45 % per update, since a
  // systematic error grows linearly, not as a random walk), 1 % per-wheel
  // scale errors and 3 mm/sqrt(m) slip turn the heading by about 0.2 deg
  // per 2 mm driven (alpha2 = 2: sqrt(2 alpha2) * 2 mm = 4 mrad), and the
  // translation is generous (22 %). Turning on the spot moves the robot
  // very little: with the sheet's slip (3 mm per sqrt(m) of wheel travel,
  // 166 mm per wheel per turn) and scale errors, about 1 to 2 mm per turn;
  // alpha4 = 1.1e-4 gives a standard deviation of 10.5 mm per radian of an
  // update's turn, about 6 mm per full turn in LocaliserConfig's 3 deg
  // updates. (0.01, as first set,
  // gave 56 mm per turn: a robot spinning at an open nest saw its cloud
  // spread by centimetres and its estimate wander while it stood still.)
  q16_16_t alpha1 = 13107;   // 0.2  rotation noise from rotation
  q16_16_t alpha2 = 131072;  // 2.0  rotation noise from translation, rad^2/m^2
  q16_16_t alpha3 = 3277;    // 0.05 translation noise from translation
  q16_16_t alpha4 = 7;       // 1.1e-4 translation noise from rotation, m^2/rad^2
  // Shorter translations have no meaningful direction: rot1 = 0.
  int32_t min_trans_for_heading_um = 200;
};

class OdomMotionModel {
 public:
  // The control: two successive odometry poses in the odometry frame.
  struct Input {
    Pose prev;
    Pose cur;
  };
  // rot1, trans, rot2 and their standard deviations, for one input.
  struct Decomposition {
    int32_t rot1 = 0;            // angle32, signed
    int32_t trans_um = 0;        // >= 0, clamped to kMaxTransUm
    int32_t rot2 = 0;            // angle32, signed
    int64_t sd_rot1_a32_q8 = 0;  // standard deviations, angle32 units * 256
    int64_t sd_trans_um_q8 = 0;  // micrometres * 256
    int64_t sd_rot2_a32_q8 = 0;
  };
  static constexpr int32_t kMaxTransUm = 1000000;  // 1 m in one update

  explicit OdomMotionModel(const OdomMotionParams& p = {});
  const OdomMotionParams& params() const { return p_; }
  // Change alpha1 (clamped as in the constructor): the localiser lowers it
  // as the odometry calibration learns the turn scale.
  void SetAlpha1(q16_16_t alpha1);

  Decomposition Decompose(const Input& u) const;
  // Move every particle by one noisy sample of the motion. Draws exactly
  // three normals per particle from *rng (none if the robot did not move).
  void Apply(const Input& u, ParticleSet* ps, Rng* rng) const;

 private:
  OdomMotionParams p_;
  FastSinCos trig_;
};

}  // namespace khep::localisation
