#include "khep/sim/ground_truth.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace khep::sim {

GroundTruth::~GroundTruth() {
  if (tum_) std::fclose(tum_);
  if (events_) std::fclose(events_);
}

bool GroundTruth::Open(const std::string& dir, std::string* err) {
  if (::mkdir(dir.c_str(), 0777) != 0 && errno != EEXIST) {
    *err = "cannot create " + dir + ": " + std::strerror(errno);
    return false;
  }
  dir_ = dir;
  tum_ = std::fopen((dir + "/trajectory.tum").c_str(), "w");
  events_ = std::fopen((dir + "/events.log").c_str(), "w");
  if (!tum_ || !events_) {
    *err = "cannot write in " + dir + ": " + std::strerror(errno);
    return false;
  }
  std::fprintf(tum_, "# khep-sim ground truth, map frame: t x y z qx qy qz qw\n");
  std::fprintf(events_, "# khep-sim events: t_s kind key=value ...\n");
  return true;
}

void GroundTruth::Pose(double t_s, const Pose2& p) {
  if (!tum_) return;
  std::fprintf(tum_, "%.3f %.6f %.6f 0 0 0 %.6f %.6f\n", t_s, p.x_m, p.y_m,
               std::sin(p.theta_rad / 2), std::cos(p.theta_rad / 2));
}

void GroundTruth::Write(const Event& e) {
  if (!events_) return;
  std::fprintf(events_, "%.3f %s%s%s\n", e.t_s, e.kind.c_str(), e.detail.empty() ? "" : " ",
               e.detail.c_str());
}

bool GroundTruth::WriteParams(const SimRobot& robot, uint64_t seed, const std::string& extra_yaml,
                              std::string* err) {
  std::FILE* f = std::fopen((dir_ + "/params.yaml").c_str(), "w");
  if (!f) {
    *err = "cannot write " + dir_ + "/params.yaml: " + std::strerror(errno);
    return false;
  }
  const World& w = robot.world();
  const DrawnParams& d = robot.drawn();
  std::fprintf(f, "# khep-sim run parameters (true values of this run)\n");
  std::fprintf(f, "world: %s\nmap: %s\nseed: %llu\n", w.path.c_str(), w.map_path.c_str(),
               static_cast<unsigned long long>(seed));
  std::fprintf(f, "wheel_base_m: %.6f\npulse_m: %.9f\n", w.robot.wheel_base_m, w.robot.pulse_m);
  std::fprintf(f, "wheel_base_error: %.6f\nleft_scale_error: %.6f\nright_scale_error: %.6f\n",
               d.wheel_base_error, d.left_scale_error, d.right_scale_error);
  auto list = [f](const char* key, const std::array<double, kIrCount>& v, const char* fmt) {
    std::fprintf(f, "%s: [", key);
    for (int k = 0; k < kIrCount; ++k) {
      std::fprintf(f, fmt, v[k]);
      std::fprintf(f, k + 1 < kIrCount ? ", " : "]\n");
    }
  };
  list("ir_gain", d.ir_gain, "%.4f");
  list("ir_floor", d.ir_floor, "%.1f");
  list("ambient_dark", d.ambient_dark, "%.1f");
  std::fprintf(f, "%s", extra_yaml.c_str());
  const bool ok = std::fclose(f) == 0;
  if (!ok) *err = "cannot write " + dir_ + "/params.yaml";
  return ok;
}

void GroundTruth::Flush() {
  if (tum_) std::fflush(tum_);
  if (events_) std::fflush(events_);
}

}  // namespace khep::sim
