// The hypotheses of a particle set, and the motion that tells them apart.
//
// A lost filter's cloud is seldom one blob: in a rectangle it sits in two
// places turned by 180 deg from each other, in a maze in every corridor that
// looks alike. FindModes() names those places: each mode with its share of
// the weight, its weighted mean pose and its spread. It is a pure function
// of the set, integer only, and deterministic (the same set gives the same
// modes, bit for bit, on every target):
//   1. every particle falls in a bin of cell_um x cell_um and one of
//      2^heading_bits headings (the bins start at the set's own minimum x
//      and y, so a shifted set bins alike);
//   2. the bins, heaviest first (ties: the lower bin key), each join the
//      first mode made so far whose seed (its heaviest bin) lies within
//      merge_um and merge_heading of the bin's centre, or seed a new mode:
//      a fixed merge rule, no iteration;
//   3. each mode's mean and spread are those of its particles, the heading
//      averaged as the signed difference from the seed's heading, so a
//      mode across the +-pi wrap has its mean there and no huge spread.
// Modes are reported heaviest first; those lighter than min_share_q16 (and
// any beyond kMaxModes) are summed into rest_share_q16.
//
// ChooseSplitMotion() then picks, among candidate motions, the one whose
// predicted IR readings differ most between the modes (sensor resetting
// aside, the classic active-localisation idea: Burgard, Fox and Thrun,
// "Active mobile robot localization", IJCAI 1997, where an action is
// chosen to reduce the entropy of the belief; here a cheaper proxy, the
// predicted readings' disagreement): each candidate turns on the spot by a
// multiple of 360 / headings deg and drives straight on until a front or
// side sensor would see a wall (the relocalise state's seek), at most
// max_drive_um. For each mode it casts the eight beams through the
// localiser's ray table (BeamMap::Range) every step_um along the drive in
// that mode's frame, from its mean and from six poses about it (sample_min_um
// or its spread along and across the drive, sample_min_mrad or its heading
// spread turned): two modes disagree at a step on each sensor where every
// pose of one expects a wall within sharp_um and every pose of the other
// ranges differ_um or more beyond (or nothing): the response curve is
// steep there, so the filter will tell them apart, and the modes' own
// uncertainty does not make up the difference. A pair's split is the
// number of such sensor-steps up to the shorter of its two drives, plus
// arrival_split when the two drives' lengths (over those poses) lie
// arrive_um or more apart, capped at split_cap; a candidate's split is the
// weight-product average over the pairs. A
// candidate on which a heavy mode (at least heavy_share_q16 of the weight
// considered) would leave free space before its wall is not safe and is
// not taken. Among the safe candidates that split the pairs by at least
// min_split, the best of split * length_scale_um / (length_scale_um +
// expected drive length) wins (ties: the smaller turn, left first): a
// short motion that splits well beats a long one that splits a little
// more. When none does, the result says so (unsplittable): IR alone
// cannot tell these modes apart (a symmetric room), and the caller keeps
// what the filter prefers.
//
// Units as in particles.hpp: micrometres, angle32 (2^32 == one turn),
// shares Q16 (65536 == the whole set's weight).
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/particles.hpp"

namespace khep::localisation {

inline constexpr int kMaxModes = 8;

struct HypothesesParams {
  int32_t cell_um = 50000;  // position bins
  int heading_bits = 3;     // 2^heading_bits heading bins, 1..8
  // A bin joins a mode whose seed is within both (bin centres).
  int32_t merge_um = 150000;
  uint32_t merge_heading = 0x20000000u;  // 45 deg
  uint32_t min_share_q16 = 3277;         // 5 %: lighter modes are rest
};

struct Mode {
  Pose mean;               // weighted mean, map frame
  uint32_t share_q16 = 0;  // share of the set's weight
  int32_t sd_xy_um = 0;    // sqrt(var x + var y)
  int32_t sd_theta_mrad = 0;
  uint32_t particles = 0;
};

struct Hypotheses {
  std::array<Mode, kMaxModes> modes{};  // heaviest first
  int count = 0;                        // modes[0..count)
  uint32_t rest_share_q16 = 0;          // weight in no reported mode
  uint32_t particles = 0;               // of the set
  // Modes holding at least min_share_q16 each.
  int CountAtLeast(uint32_t min_share_q16) const {
    int n = 0;
    for (int i = 0; i < count; i++) n += modes[static_cast<size_t>(i)].share_q16 >= min_share_q16;
    return n;
  }
};

// FindModes with its scratch kept: after the first calls on sets of a
// given size, Find() allocates nothing.
class ModeFinder {
 public:
  // Throws std::invalid_argument for bad parameters (a cell under 1 mm,
  // heading_bits outside 1..8).
  explicit ModeFinder(const HypothesesParams& params = {});
  Hypotheses Find(const ParticleSet& ps);
  const HypothesesParams& params() const { return p_; }

 private:
  struct Bin {
    uint64_t key;
    uint64_t w;  // summed weights, Q12 each
    int32_t cx_um, cy_um;
    uint32_t ctheta;
    int mode;
  };
  struct Acc {  // one mode's sums (weights Q12, offsets um, turns angle32)
    uint64_t w = 0;
    uint32_t n = 0;
    int64_t sx = 0, sy = 0, st = 0;
    Pose mean;
    uint64_t vxy = 0;  // sum of w * squared distance / 16
    uint64_t vt = 0;   // sum of w * squared turn, mrad^2
  };
  HypothesesParams p_;
  std::vector<std::pair<uint64_t, uint32_t>> keyed_;  // (bin key, particle index)
  std::vector<uint32_t> w_;                           // per particle, Q12
  std::vector<uint32_t> bin_of_;                      // per particle
  std::vector<Bin> bins_;
  std::vector<uint32_t> order_;
  std::vector<uint32_t> seeds_;  // per mode, its heaviest bin
  std::vector<Acc> acc_;
};

// One-off form of ModeFinder::Find.
Hypotheses FindModes(const ParticleSet& ps, const HypothesesParams& params = {});

struct SplitMotionParams {
  int headings = 16;              // candidate turns: k * 360 / headings deg
  int32_t step_um = 10000;        // prediction step along the drive
  int32_t max_drive_um = 800000;  // a drive without a wall ends here
  int32_t stop_um = 50000;        // a sensor 0..5 ranging this near: at the wall
  int32_t sharp_um = 55000;       // readings are compared within this range...
  int32_t differ_um = 10000;      // ...and differ by this much
  // Each mode's drive is also cast from poses sample_min_um (or its spread
  // per axis, if more) ahead, behind and to each side of its mean, and
  // turned by sample_min_mrad (or its heading spread) either way: a
  // reading splits two modes only when it does from every such pose.
  int32_t sample_min_um = 15000;
  int32_t sample_min_mrad = 70;  // 4 deg
  // Drives whose lengths (over those poses) end arrive_um or more apart
  // add arrival_split: one mode finds its wall where the other still
  // expects open floor.
  int32_t arrive_um = 20000;
  int arrival_split = 4;
  int min_split = 4;                // sensor-steps: less does not split a pair
  int split_cap = 40;               // a pair's split counts up to this
  uint32_t min_share_q16 = 6554;    // 10 %: modes considered
  uint32_t heavy_share_q16 = 9830;  // 15 % of the weight considered: must be safe
  int32_t length_scale_um = 300000;
};

struct SplitMotion {
  bool found = false;         // a safe candidate splits the modes
  bool unsplittable = false;  // several modes, and no safe candidate splits them
  int modes = 0;              // modes considered
  int candidate = -1;         // the turn's index k (turn = k * 360 / headings deg)
  int32_t turn_mdeg = 0;      // the turn, counter-clockwise, (-180000, 180000]
  int32_t split_q8 = 0;       // the chosen candidate's split, sensor-steps * 256
  int32_t length_um = 0;      // its weighted expected drive length
  int32_t safe_candidates = 0;
};

// The drive of one candidate as one mode would see it (tests, and the
// chooser's own prediction): the readings every step_um, and how it ends.
struct DrivePrediction {
  std::vector<std::array<int32_t, IrBeamModel::kMaxSensors>> ranges_um;  // kNoHit: none
  int32_t length_um = 0;  // where a sensor 0..5 first ranged within stop_um
  bool reached_wall = false;
  bool safe = true;  // every step's centre free space up to the end
};
DrivePrediction PredictDrive(const Pose& start, uint32_t turn, const BeamMap& map,
                             const std::vector<IrSensorPose>& sensors,
                             const SplitMotionParams& params);

// Needs sensors (at most IrBeamModel::kMaxSensors; sensors 0..5 are the
// front and sides that end a seek). Pure, integer only.
SplitMotion ChooseSplitMotion(const Hypotheses& h, const BeamMap& map,
                              const std::vector<IrSensorPose>& sensors,
                              const SplitMotionParams& params = {});

}  // namespace khep::localisation
