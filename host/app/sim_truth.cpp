#include "khep/app/sim_truth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace khep::app {

bool TruthTrack::Load(const std::string& path, std::string* error) {
  poses_.clear();
  std::ifstream in(path);
  if (!in) {
    *error = "cannot read " + path;
    return false;
  }
  std::string line;
  int n = 0;
  bool pending_bad = false;
  int bad_line = 0;
  while (std::getline(in, line)) {
    n++;
    if (line.empty() || line[0] == '#') continue;
    if (pending_bad) {  // a bad line that was not the last one
      *error = path + ":" + std::to_string(bad_line) + ": not a TUM pose line";
      return false;
    }
    double t, x, y, z, qx, qy, qz, qw;
    if (std::sscanf(line.c_str(), "%lf %lf %lf %lf %lf %lf %lf %lf", &t, &x, &y, &z, &qx, &qy, &qz,
                    &qw) != 8 ||
        in.eof()) {
      // in.eof(): the line had no newline, i.e. the file was cut mid-line.
      if (in.eof()) break;
      pending_bad = true;
      bad_line = n;
      continue;
    }
    TruePose p;
    p.t_s = t;
    p.x_m = x;
    p.y_m = y;
    p.theta_rad = 2.0 * std::atan2(qz, qw);
    if (!poses_.empty() && p.t_s < poses_.back().t_s) {
      *error = path + ":" + std::to_string(n) + ": time goes backwards";
      return false;
    }
    poses_.push_back(p);
  }
  return true;
}

bool TruthTrack::At(double t_s, TruePose* out, double max_gap_s) const {
  if (poses_.empty()) return false;
  auto it = std::lower_bound(poses_.begin(), poses_.end(), t_s,
                             [](const TruePose& p, double t) { return p.t_s < t; });
  const TruePose* best = nullptr;
  if (it != poses_.end()) best = &*it;
  if (it != poses_.begin()) {
    const TruePose* before = &*(it - 1);
    if (!best || t_s - before->t_s <= best->t_s - t_s) best = before;
  }
  if (std::fabs(best->t_s - t_s) > max_gap_s) return false;
  *out = *best;
  return true;
}

}  // namespace khep::app
