// Where the robot can see: how well each place and heading constrains the
// pose, from the known map and the IR beam model, precomputed once per map.
//
// For every cell of a coarse grid (cell_um, default 20 mm) and each of
// 2^heading_bits headings (default 16), the robot's centre is put on the
// cell centre and each of the model's sensors is cast through the BeamMap
// (the ray table the filter weights with, cone included). A beam whose
// expected range is within the model's usable range (IrBeamParams::
// max_range_um) counts as seeing a wall. Its information on the pose is
// that of a Gaussian range reading: with g = d range / d pose (the range's
// gradient, taken by central differences on the table, one map cell either
// side) and sigma the model's range sigma at that range (IrBeamModel::
// SigmaUm: the raw noise over the curve's slope, so d reading / d range is
// in it), the beam adds g g^T / sigma^2 (Fisher information; Thrun et al.,
// Probabilistic Robotics, section 6.3, and the sensing term of Roy et al.,
// "Coastal navigation", ICRA 1999). The gradient is normal to the wall, not
// along the beam: a beam at angle a to a flat wall's normal reads
// d / cos(a), so it constrains the distance to the wall by 1 / cos(a) and
// nothing along it. The position part is a 2x2 matrix; its smaller
// eigenvalue, as a standard deviation, is the constraint along the weakest
// direction. The heading part is the scalar (d range / d heading)^2 /
// sigma^2, cross terms left out.
//
// Why 20 mm and 16 headings: the IR sees about 6 cm, three such cells, and
// the range sigma changes over centimetres, so finer cells add little to a
// picture of where the robot can see or to a planner's choice of route
// (its own cells are 10 mm); 16 headings are 22.5 deg apart, finer than
// the 30 deg cone, so no wall falls between two bins. iar2016 (1.75 x
// 1.02 m) is 4500 cells, 72000 (cell, heading) entries of 8 beams, about
// 20 ms.
//
// Units: information in Q16.16 per mm^2 (position) and per rad^2
// (heading), standard deviations in micrometres and microradians. Integer
// only and deterministic, like the rest of this folder.
#pragma once

#include <cstdint>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"

namespace khep::localisation {

struct LocalisabilityParams {
  int32_t cell_um = 20000;  // grid cell edge, >= the BeamMap's cell
  int heading_bits = 4;     // 2^heading_bits headings, 2..6
  // The range gradient's components are clamped to +-max_gradient (Q8,
  // 4.0: a beam 76 deg off a wall's normal), so a grazing beam, whose range
  // jumps between wall cells, does not count as a sharp one.
  int32_t max_gradient_q8 = 4 << 8;
};

class Localisability {
 public:
  // A standard deviation no beam constrains (also: not free space).
  static constexpr int32_t kUnconstrained = INT32_MAX;

  // The information at one (cell, heading).
  struct Info {
    uint8_t beams = 0;    // beams seeing a wall within the usable range
    int64_t ixx_q16 = 0;  // position information, per mm^2, Q16.16
    int64_t ixy_q16 = 0;
    int64_t iyy_q16 = 0;
    int64_t itt_q16 = 0;  // heading information, per rad^2, Q16.16
  };
  // What the information says, for one heading or for a cell.
  struct Summary {
    bool free = false;  // the cell centre is free space for the robot (BeamMap::IsFree)
    int beams = 0;      // per heading: the count; per cell: the best over headings
    // Standard deviation along the weakest and the strongest direction
    // (1 / sqrt of the eigenvalues), um; kUnconstrained when that
    // eigenvalue is 0.
    int32_t weak_sd_um = kUnconstrained;
    int32_t strong_sd_um = kUnconstrained;
    // The weakest direction, a unit vector in Q14 (x >= 0; (0, 1) when
    // x == 0), map frame. (1, 0) when nothing is constrained.
    int32_t weak_x_q14 = 1 << 14;
    int32_t weak_y_q14 = 0;
    int64_t heading_sd_urad = kUnconstrained;  // 1 / sqrt(itt)
  };

  // map and model are read during construction only. Throws
  // std::invalid_argument for bad parameters.
  Localisability(const BeamMap& map, const IrBeamModel& model,
                 const LocalisabilityParams& params = {});

  int32_t width() const { return width_; }
  int32_t height() const { return height_; }
  int32_t cell_um() const { return params_.cell_um; }
  int32_t origin_x_um() const { return origin_x_um_; }
  int32_t origin_y_um() const { return origin_y_um_; }
  int headings() const { return 1 << params_.heading_bits; }
  // Heading of bin k, angle32 (k * one turn / headings()).
  uint32_t Heading(int k) const { return static_cast<uint32_t>(k) << (32 - params_.heading_bits); }
  // The cell holding a map point, or false outside the grid.
  bool CellOf(int32_t x_um, int32_t y_um, int32_t* ix, int32_t* iy) const;

  // ix, iy, k must be in range.
  const Info& At(int32_t ix, int32_t iy, int k) const {
    return info_[(static_cast<size_t>(iy) * static_cast<size_t>(width_) + static_cast<size_t>(ix)) *
                     static_cast<size_t>(headings()) +
                 static_cast<size_t>(k)];
  }
  bool Free(int32_t ix, int32_t iy) const {
    return free_[static_cast<size_t>(iy) * static_cast<size_t>(width_) + static_cast<size_t>(ix)];
  }
  // One heading's summary.
  Summary AtHeading(int32_t ix, int32_t iy, int k) const;
  // The heading-free summary: the information averaged over the headings
  // (a robot passing through turns and sees the cell from more than one),
  // and the best count.
  Summary AtCell(int32_t ix, int32_t iy) const;

  // Eigen-summary of a position information matrix (exposed for tests).
  static void Summarise(const Info& info, Summary* out);

 private:
  LocalisabilityParams params_;
  int32_t width_ = 0, height_ = 0, origin_x_um_ = 0, origin_y_um_ = 0;
  std::vector<Info> info_;     // [iy][ix][k]
  std::vector<uint8_t> free_;  // [iy][ix]
};

}  // namespace khep::localisation
