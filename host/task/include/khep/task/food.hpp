// Food: the lamps the robot finds with its own ambient-light sensors, and
// the list of food sites it knows.
//
// Ambient values are 0..1023, smaller = more light; darkness reads about
// 450..520 (each sensor differs), a 50 W lamp gives about 250 at 200 mm,
// 100 at 100 mm and 75 at 75 mm (hardware sheet section 3). The thresholds
// below are therefore absolute values with margin, all configurable.
//
// AmbientTracker keeps, per sensor, the darkest value seen (its dark level,
// at least dark_floor), and from each sample:
//   - the brightest reading (the minimum value) and its sensor;
//   - a light direction: the sum over sensors of (dark_i - value_i) times
//     the unit vector of sensor i's bearing, turned into the map frame with
//     the pose of the sample, so it stays valid while the robot turns
//     between two AMBIENT frames (10 Hz against 50 Hz telemetry);
//   - debounced flags: light_near() after confirm_samples consecutive
//     samples below detect_below, at_food() likewise below pickup_below;
//   - a rough lamp position: the brightest value turned into a distance by
//     the rnr-sdk lamp table (LampDistance_m), placed along the light
//     direction from the sensor ring. Light from several lamps adds up, so
//     this is only good for telling which known site (if any) is shining.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "khep/control/drive.hpp"

namespace khep::task {

using control::Point2;
using khep::Pose2;

constexpr int kAmbientCount = 8;
using AmbientReadings = std::array<uint16_t, kAmbientCount>;

struct FoodSensing {
  uint16_t detect_below = 200;  // a lamp within about 170 mm: go and get it
  uint16_t pickup_below = 80;   // a sensor within about 80 mm of it: picked up
  int confirm_samples = 2;      // consecutive AMBIENT samples for either flag
  // A sensor's dark level is the darkest value it has shown, but never
  // below this (the low end of the 450..520 darkness readings), so a first
  // sample taken in the light does not pass for darkness.
  double dark_floor = 450;
  // Sensor bearings in the robot frame, radians (hardware sheet section 1,
  // Player's poses: 90, 45, 0, 0, -45, -90, 180, 180 degrees). UNCERTAIN.
  std::array<double, kAmbientCount> bearing_rad = {
      1.5707963267948966, 0.7853981633974483, 0, 0, -0.7853981633974483, -1.5707963267948966,
      3.141592653589793,  3.141592653589793};
  // A found lamp becomes a landmark for the localiser (FoodSite::landmark)
  // from pick-ups made while the estimate was confident. Each fix is where
  // the robot stands over the lamp at the end of a pick-up, whose own error
  // is taken as landmark_fix_sd_m per axis (the robot stops within a few
  // cm of where the light says the lamp is; UNCERTAIN), added to the
  // estimate's spread. A fix farther than landmark_conflict_sigmas standard deviations
  // from the landmark so far says one of them was made in a wrong frame (a
  // confident estimate can be a mirror of the truth in a symmetric room):
  // the landmark is dropped until fixed afresh. The spread is never taken
  // below landmark_min_sd_m (the fixes share the estimate's biases). The
  // localiser uses a landmark only once landmark_min_fixes fixes agree: the
  // estimate's confident flag can hold on a wrong pose for seconds (widebox,
  // tuning seed 101: confident at 30 s with the estimate 0.98 m off, its
  // first pick-up 3.5 s later), and a lamp fixed in a wrong frame would hold
  // the estimate in it; two pick-ups at one lamp that agree are far less
  // often both wrong in the same way.
  int landmark_min_fixes = 2;  // khepd: lamp_model.min_fixes
  double landmark_fix_sd_m = 0.04;
  double landmark_conflict_sigmas = 3;
  double landmark_min_sd_m = 0.02;
};

// Distance (m) from a 50 W lamp at which a sensor facing it reads value:
// the rnr-sdk table (500 far, 450 at 900 mm, 400 at 550 mm, 250 at 200 mm,
// 100 at 100 mm, 75 at 75 mm), linear between its points and toward 0 m
// at 50 (full light), clamped to 0..0.9 m. UNCERTAIN: one lamp, one sensor, white-light table.
double LampDistance_m(uint16_t value);

class AmbientTracker {
 public:
  explicit AmbientTracker(const FoodSensing& params = {});

  // One AMBIENT sample and the pose estimate at its time.
  void Update(const AmbientReadings& values, const Pose2& pose);
  bool has_sample() const { return has_sample_; }
  uint16_t min_value() const { return min_value_; }  // brightest reading
  int min_sensor() const { return min_sensor_; }
  bool light_near() const { return near_count_ >= params_.confirm_samples; }
  bool at_food() const { return food_count_ >= params_.confirm_samples; }
  // Map-frame direction of the light, when any sensor reads brighter than
  // its dark level.
  std::optional<double> light_heading_rad() const { return heading_; }
  // Where the light seems to come from (map frame), when it has a direction.
  std::optional<Point2> lamp_estimate() const { return lamp_; }
  // Forget the debounce counts (after a pick-up, so the next lamp must be
  // confirmed afresh); dark levels are kept.
  void ResetFlags();
  const FoodSensing& params() const { return params_; }

 private:
  FoodSensing params_;
  std::array<double, kAmbientCount> dark_;
  bool has_sample_ = false;
  uint16_t min_value_ = 1023;
  int min_sensor_ = -1;
  int near_count_ = 0;
  int food_count_ = 0;
  std::optional<double> heading_;
  std::optional<Point2> lamp_;
};

// One known food source.
struct FoodSite {
  int id = 0;            // 1, 2, ... in order of discovery
  Point2 position;       // map frame: the lamp as estimated from the light
                         // at its pick-ups (a running mean), or where
                         // the key was pressed
  bool carried = false;  // picked up this round, not yet delivered
  int pickups = 0;
  int misses = 0;         // arrivals in a row that found it dark
  uint32_t found_ms = 0;  // robot time of its discovery
  // The lamp as a landmark (FoodSensing, FixLandmark): the mean of the
  // fixes, weighted by their spreads, and its standard deviation per axis;
  // landmark_fixes == 0: not a landmark (yet, or dropped after a conflict);
  // landmark_ready: enough fixes agree for the localiser to use it.
  int landmark_fixes = 0;
  bool landmark_ready = false;
  Point2 landmark;
  double landmark_sd_m = 0;
};

// Folds one fix of a site's lamp (at, made while the estimate was confident
// with position spread estimate_sd_m per axis) into its landmark.
void FixLandmark(FoodSite* site, Point2 at, double estimate_sd_m, const FoodSensing& params);

// The list of sites. Deterministic order (by id).
class FoodSites {
 public:
  // The site nearest p within radius_m, if any (ties: lower id).
  FoodSite* Near(Point2 p, double radius_m);
  const FoodSite* Near(Point2 p, double radius_m) const;
  FoodSite* Find(int id);
  // A new site at p; returns it.
  FoodSite& Add(Point2 p, uint32_t t_ms);
  // Remove a site (forgotten after too many misses).
  void Remove(int id);
  // After a drop-off: everything is available again.
  void ReleaseAll();
  int carried() const;
  int available() const;  // known and not carried
  const std::vector<FoodSite>& all() const { return sites_; }
  bool empty() const { return sites_.empty(); }

 private:
  std::vector<FoodSite> sites_;
  int next_id_ = 1;
};

}  // namespace khep::task
