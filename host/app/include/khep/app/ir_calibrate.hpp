// `khepd calibrate`: the routine that measures each IR sensor's response in
// a known arena, and the fit of the host's sensor model to what it measured
// (khep/localisation/ir_calibration.hpp: floor, gain, curve exponent).
//
// The robot starts at the world's start pose, as for `khepd run` (the pose
// must be right: every expected range comes from it and the odometry). It
// turns to face the nearest wall (the map, from the start pose), drives
// towards it until its body is 10 mm from it, and there sweeps: half a turn
// left, a whole turn right, half a turn left, back to facing the wall, so
// every sensor passes the wall at every angle, and a wheel-base error in the
// odometry cancels out on the way back instead of piling up over turns.
// Then it backs off slowly and sweeps again at 25 and 45 mm, and stops:
// three sweeps, as few as cover the curve, since every turn adds wheel slip
// to the dead-reckoned heading. A sweep turns in steps of 5 degrees and holds still for 200 ms
// after each: a reading is some tens of ms old when it arrives (the BIOS
// refreshes every 20 ms), so while turning it belongs to another pose, and
// the error is worst where the curve is steepest. In the last 120 ms of
// each hold, each sensor's reading is
// filed under the range the host's beam model expects for it at the
// dead-reckoned pose: the host's cone (ir_model: cone_deg, rays, the same
// Gaussian weights as the localiser's BeamMap) cast exactly through the
// map, each ray's hit projected on the axis and turned into signal by the
// host's curve, the weighted mean. Readings are filed by that expected
// signal, a sum and a count per bin (8 x 177 bins: the memory is the same
// whatever the run's length).
//
// The fit, per sensor: the floor is the mean reading with nothing expected
// within 120 mm; the gain and the exponent come from a weighted least-squares
// line through log(reading - floor) against log(expected signal), over the
// bins of 5 counts of expected signal or more whose mean stays below
// saturation (weights: the bin's count over the variance of the log
// signal, 10 % relative noise plus 6 counts of floor noise). With too
// little spread in range the exponent stays 1 and only the gain is fitted.
// Double precision is fine here: the fit runs once, after the run, and its
// result is what the localiser reads (as integers).
#ifndef KHEP_HOST_APP_IR_CALIBRATE_HPP_
#define KHEP_HOST_APP_IR_CALIBRATE_HPP_

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "khep/app/khepd_config.hpp"
#include "khep/app/world_info.hpp"
#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_calibration.hpp"
#include "khep/mapping/ir_response.hpp"
#include "khep/pose.hpp"

namespace khep::app {

// What the routine gathered for one sensor: readings per expected
// reference signal (the host curve's value minus its far value, through
// the host's cone), in bins of 1/16 of an octave from 1 to 2048 counts;
// bin kBins: nothing expected within 120 mm.
struct IrRangeBins {
  static constexpr int kBins = 176;
  std::array<double, kBins + 1> sum{};     // readings
  std::array<double, kBins + 1> signal{};  // expected reference signals
  std::array<uint32_t, kBins + 1> count{};
  static int BinOf(double expected_signal);  // kBins for <= 0
  void Add(double expected_signal, double raw) {
    const size_t b = static_cast<size_t>(BinOf(expected_signal));
    sum[b] += raw;
    signal[b] += expected_signal;
    count[b]++;
  }
};

struct IrSensorFit {
  localisation::IrSensorCalibration cal;
  bool floor_fitted = false;  // false: too few far readings (the floor given stays)
  bool gain_fitted = false;
  bool exponent_fitted = false;
  uint32_t far_samples = 0;
  uint32_t near_samples = 0;  // readings in the bins of the gain fit (a wall in view)
  double rms_misfit_raw = 0;  // of the bin means against the fitted model
};

// Fits one sensor (see above). curve: the host's response curve; floor,
// gain and exponent stay at `prior` where the data cannot tell.
IrSensorFit FitIrSensor(const IrRangeBins& bins, const mapping::IrResponse& curve,
                        const localisation::IrSensorCalibration& prior);

class IrCalibrationRoutine {
 public:
  // Throws ConfigError when the world has no map, or no wall within 0.5 m
  // of the start pose for the robot to calibrate against.
  IrCalibrationRoutine(const Config& config, const WorldInfo& world);
  ~IrCalibrationRoutine();

  struct Command {
    int left = 0, right = 0;  // SET_SPEED units
  };
  // One TELEMETRY: mission time, the dead-reckoned pose (map frame) and the
  // raw readings. Returns the wheels' command.
  Command Step(uint64_t t_ms, const Pose2& pose, const uint16_t* ir_raw, int n);
  bool done() const { return phase_ == Phase::kDone; }
  const char* phase_name() const;
  const std::vector<IrRangeBins>& bins() const { return bins_; }
  // Every sensor's fit (done() or not).
  std::vector<IrSensorFit> Fit() const;
  double wall_heading_rad() const { return wall_heading_rad_; }
  double wall_distance_m() const { return wall_distance_m_; }

 private:
  enum class Phase { kFace, kApproach, kSweep, kBack, kDone };
  void StartSweep(uint64_t t_ms, const Pose2& pose);
  void Record(const Pose2& pose, const uint16_t* ir_raw, int n);
  Command TurnTo(double target_rad, const Pose2& pose, bool* there) const;
  double ExpectedSignal(const Pose2& pose, int sensor) const;

  Config config_;
  mapping::IrResponse curve_;
  std::unique_ptr<localisation::BeamMap> map_;
  std::vector<localisation::IrSensorPose> mounts_;
  std::vector<IrRangeBins> bins_;
  Pose2 start_;
  double wall_heading_rad_ = 0;
  double wall_distance_m_ = 0;  // centre to the wall along wall_heading at the start
  Phase phase_ = Phase::kFace;
  size_t standoff_ = 0;         // index into the gaps swept at
  double step_target_rad_ = 0;  // the sweep's next stop (relative heading)
  bool holding_ = false;
  uint64_t hold_from_ms_ = 0;
  int sweep_leg_ = 0;  // 0..3: +180, -180, 0 (relative to the wall heading), then done
  double sweep_turned_rad_ = 0;
  double last_theta_ = 0;
  bool have_last_ = false;
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_IR_CALIBRATE_HPP_
