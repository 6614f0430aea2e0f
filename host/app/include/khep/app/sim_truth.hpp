// The simulator's true pose track, sim/trajectory.tum (format:
// tools/sim/include/khep/sim/ground_truth.hpp), as the map-only mode's input:
// that mode maps from the true poses, after the run, by replaying the log
// with this track beside it. Scoring against the truth is not done here but
// by tools/eval (khep-eval). khep-sim buffers the file and flushes it when
// it ends, so it is read only once the simulator has exited: never while
// the run's decisions are being made.
#ifndef KHEP_HOST_APP_SIM_TRUTH_HPP_
#define KHEP_HOST_APP_SIM_TRUTH_HPP_

#include <cstdint>
#include <string>
#include <vector>

namespace khep::app {

struct TruePose {
  double t_s = 0;
  double x_m = 0, y_m = 0, theta_rad = 0;
};

class TruthTrack {
 public:
  // Reads a TUM file ('#' lines skipped). False with *error naming the file
  // and line when it cannot be read or a line is malformed (a torn last
  // line, as after a crash, is skipped).
  bool Load(const std::string& path, std::string* error);
  bool empty() const { return poses_.empty(); }
  size_t size() const { return poses_.size(); }
  // The pose nearest to t_s (ties: the earlier); false when empty or t_s
  // is more than max_gap_s from every pose.
  bool At(double t_s, TruePose* out, double max_gap_s = 0.05) const;
  double end_s() const { return poses_.empty() ? 0 : poses_.back().t_s; }

 private:
  std::vector<TruePose> poses_;  // increasing t_s
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_SIM_TRUTH_HPP_
