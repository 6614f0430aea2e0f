// Ground-truth output of a run (--out DIR):
//   DIR/trajectory.tum  true pose, TUM format "t x y z qx qy qz qw" (seconds
//                       of sim time = firmware time / 1000, metres, map frame,
//                       z = 0, yaw-only quaternion), one line per period
//   DIR/events.log      "t_s kind key=value ..." lines (collision, lamp,
//                       nest, kidnap, start, end), sim time
//   DIR/params.yaml     the run's seed and every per-run draw (systematic
//                       odometry errors, per-sensor IR gain and floor, dark
//                       ambient levels), for evaluation
// Lines starting with '#' are comments (evo and numpy both skip them).
#pragma once

#include <cstdio>
#include <string>

#include "khep/sim/robot.hpp"

namespace khep::sim {

class GroundTruth {
 public:
  GroundTruth() = default;
  ~GroundTruth();
  GroundTruth(const GroundTruth&) = delete;
  GroundTruth& operator=(const GroundTruth&) = delete;

  // Create dir (one level) and the files. Returns false with *err set.
  bool Open(const std::string& dir, std::string* err);
  bool is_open() const { return tum_ != nullptr; }

  void Pose(double t_s, const Pose2& p);
  void Write(const Event& e);
  // params.yaml: written once, at start.
  bool WriteParams(const SimRobot& robot, uint64_t seed, const std::string& extra_yaml,
                   std::string* err);
  void Flush();

 private:
  std::string dir_;
  std::FILE* tum_ = nullptr;
  std::FILE* events_ = nullptr;
};

}  // namespace khep::sim
