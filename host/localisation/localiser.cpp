#include "localiser.hpp"

#include <algorithm>
#include <stdexcept>

#include "fx_math.hpp"

namespace khep::localisation {

namespace {
BeamMapParams WithRange(BeamMapParams b, int32_t range_um) {
  b.max_range_um = std::max(b.max_range_um, range_um);
  return b;
}
int32_t AbsA32(int32_t a) { return a == INT32_MIN ? INT32_MAX : (a < 0 ? -a : a); }
}  // namespace

Pose ScanGuidedSampler::Sample(Rng* rng) const {
  if (tries_ == 1) return map_->SampleFree(rng);
  Pose cand[64];
  q16_16_t ll[64];
  q16_16_t top = INT32_MIN;
  for (int k = 0; k < tries_; k++) {
    cand[k] = map_->SampleFree(rng);
    ll[k] = ir_->Evaluate(scan_, cand[k].x_um, cand[k].y_um, cand[k].theta);
    top = std::max(top, ll[k]);
  }
  // Draw one in proportion to 2^(ll - top) (Q0.32 weights).
  uint64_t w[64], total = 0;
  for (int k = 0; k < tries_; k++) {
    const int64_t e = static_cast<int64_t>(ll[k]) - top;
    total += fx::Exp2Neg(e < INT32_MIN ? INT32_MIN : static_cast<q16_16_t>(e));
    w[k] = total;
  }
  const uint64_t u = rng->Below64(total);
  int k = 0;
  while (w[k] <= u) k++;
  return cand[k];
}

Localiser::Localiser(const mapping::CellMap& map, const LocaliserConfig& config)
    : cfg_(config),
      map_(std::make_unique<BeamMap>(map, WithRange(config.beam_map, config.ir.max_range_um))),
      ir_(std::make_unique<IrBeamModel>(map_.get(), mapping::IrResponse(config.ir_curve),
                                        config.ir)),
      motion_(config.motion),
      filter_(config.filter),
      min_rot_a32_(Angle32FromMdeg(config.update_min_rot_mdeg)) {
  if (map_->free_cell_count() == 0)
    throw std::invalid_argument("Localiser: the map has no free space for the robot");
}

void Localiser::StartAt(const Pose& pose) {
  const uint32_t n = std::clamp(cfg_.start_particles, cfg_.filter.n_min, cfg_.filter.n_max);
  filter_.InitGaussian(pose, cfg_.start_sd_xy_um,
                       UradFromAngle32(static_cast<int32_t>(Angle32FromMdeg(cfg_.start_sd_theta_mdeg))),
                       n);
  estimate_ = filter_.ComputeEstimate(estimate_.t_ms);
}

void Localiser::StartGlobal() {
  filter_.InitUniform(*map_, cfg_.filter.n_max);
  estimate_ = filter_.ComputeEstimate(estimate_.t_ms);
}

bool Localiser::Update(uint32_t t_ms, const Pose& odom, const uint16_t* ir_raw, int n_ir) {
  if (!have_odom_) {
    have_odom_ = true;
    last_odom_ = odom;
    estimate_.t_ms = t_ms;
    return false;
  }
  const int64_t dx = static_cast<int64_t>(odom.x_um) - last_odom_.x_um;
  const int64_t dy = static_cast<int64_t>(odom.y_um) - last_odom_.y_um;
  const int64_t min_d = cfg_.update_min_trans_um;
  const int32_t dth = static_cast<int32_t>(odom.theta - last_odom_.theta);
  if (dx * dx + dy * dy < min_d * min_d && static_cast<uint32_t>(AbsA32(dth)) < min_rot_a32_)
    return false;

  filter_.Predict(motion_, OdomMotionModel::Input{last_odom_, odom});
  last_odom_ = odom;
  IrBeamModel::Input z;
  z.count = std::min(n_ir, IrBeamModel::kMaxSensors);
  for (int j = 0; j < z.count; j++) z.raw[j] = ir_raw[j];
  filter_.Correct(*ir_, z);
  last_resample_ = filter_.Resample(ScanGuidedSampler(map_.get(), ir_.get(), z, cfg_.injection_tries));
  estimate_ = filter_.ComputeEstimate(t_ms);
  updates_++;
  return true;
}

}  // namespace khep::localisation
