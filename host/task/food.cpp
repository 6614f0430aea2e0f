#include "khep/task/food.hpp"

#include <algorithm>
#include <cmath>

namespace khep::task {

double LampDistance_m(uint16_t value) {
  static const double kValue[] = {50, 75, 100, 250, 400, 450};
  static const double kDist[] = {0, 0.075, 0.100, 0.200, 0.550, 0.900};
  if (value <= kValue[0]) return 0;
  for (int i = 1; i < 6; ++i) {
    if (value <= kValue[i]) {
      const double t = (value - kValue[i - 1]) / (kValue[i] - kValue[i - 1]);
      return kDist[i - 1] + t * (kDist[i] - kDist[i - 1]);
    }
  }
  return 0.9;
}

AmbientTracker::AmbientTracker(const FoodSensing& params) : params_(params) {
  dark_.fill(params_.dark_floor);
}

void AmbientTracker::ResetFlags() {
  near_count_ = 0;
  food_count_ = 0;
}

void AmbientTracker::Update(const AmbientReadings& values, const Pose2& pose) {
  has_sample_ = true;
  min_value_ = 1023;
  min_sensor_ = -1;
  double lx = 0, ly = 0;
  for (int i = 0; i < kAmbientCount; ++i) {
    dark_[i] = std::max(dark_[i], static_cast<double>(values[i]));
    if (values[i] < min_value_) {
      min_value_ = values[i];
      min_sensor_ = i;
    }
    const double w = dark_[i] - values[i];
    lx += w * std::cos(params_.bearing_rad[i]);
    ly += w * std::sin(params_.bearing_rad[i]);
  }
  // Only a clear excess over the noise gives a direction.
  if (std::hypot(lx, ly) > 20) {
    heading_ = khep::WrapAngle(pose.theta_rad + std::atan2(ly, lx));
    // The sensors sit about 30 mm from the centre (hardware sheet section 1).
    const double d = LampDistance_m(min_value_) + 0.03;
    lamp_ = Point2{pose.x_m + d * std::cos(*heading_), pose.y_m + d * std::sin(*heading_)};
  } else {
    heading_.reset();
    lamp_.reset();
  }
  // Debounce: one noisy sample (3 % noise, 10 Hz) must not start a homing.
  near_count_ = min_value_ < params_.detect_below ? near_count_ + 1 : 0;
  food_count_ = min_value_ < params_.pickup_below ? food_count_ + 1 : 0;
}

void FixLandmark(FoodSite* site, Point2 at, double estimate_sd_m, const FoodSensing& params) {
  const double var_fix =
      estimate_sd_m * estimate_sd_m + params.landmark_fix_sd_m * params.landmark_fix_sd_m;
  const double var_min = params.landmark_min_sd_m * params.landmark_min_sd_m;
  if (site->landmark_fixes == 0) {
    site->landmark = at;
    site->landmark_sd_m = std::sqrt(std::max(var_fix, var_min));
    site->landmark_fixes = 1;
    site->landmark_ready = params.landmark_min_fixes <= 1;
    return;
  }
  const double var_old = site->landmark_sd_m * site->landmark_sd_m;
  const double d = std::hypot(at.x_m - site->landmark.x_m, at.y_m - site->landmark.y_m);
  if (d > params.landmark_conflict_sigmas * std::sqrt(var_old + var_fix)) {
    site->landmark_fixes = 0;
    site->landmark_ready = false;
    site->landmark_sd_m = 0;
    return;
  }
  const double k = var_old / (var_old + var_fix);
  site->landmark = {site->landmark.x_m + k * (at.x_m - site->landmark.x_m),
                    site->landmark.y_m + k * (at.y_m - site->landmark.y_m)};
  site->landmark_sd_m = std::sqrt(std::max(var_old * var_fix / (var_old + var_fix), var_min));
  ++site->landmark_fixes;
  site->landmark_ready = site->landmark_fixes >= params.landmark_min_fixes;
}

FoodSite* FoodSites::Near(Point2 p, double radius_m) {
  FoodSite* best = nullptr;
  double best_d = radius_m;
  for (FoodSite& s : sites_) {
    const double d = std::hypot(s.position.x_m - p.x_m, s.position.y_m - p.y_m);
    if (d < best_d) {
      best_d = d;
      best = &s;
    }
  }
  return best;
}

const FoodSite* FoodSites::Near(Point2 p, double radius_m) const {
  return const_cast<FoodSites*>(this)->Near(p, radius_m);
}

FoodSite* FoodSites::Find(int id) {
  for (FoodSite& s : sites_) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

FoodSite& FoodSites::Add(Point2 p, uint32_t t_ms) {
  FoodSite s;
  s.id = next_id_++;
  s.position = p;
  s.found_ms = t_ms;
  sites_.push_back(s);
  return sites_.back();
}

void FoodSites::Remove(int id) {
  sites_.erase(
      std::remove_if(sites_.begin(), sites_.end(), [id](const FoodSite& s) { return s.id == id; }),
      sites_.end());
}

void FoodSites::ReleaseAll() {
  for (FoodSite& s : sites_) s.carried = false;
}

int FoodSites::carried() const {
  return static_cast<int>(
      std::count_if(sites_.begin(), sites_.end(), [](const FoodSite& s) { return s.carried; }));
}

int FoodSites::available() const { return static_cast<int>(sites_.size()) - carried(); }

}  // namespace khep::task
