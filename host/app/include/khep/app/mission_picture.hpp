// The mission picture of a run folder, mission.png and mission.svg: the arena
// (the known map's walls, the walls khepd mapped faint beneath them), the
// estimated track and, with the simulator, the true one, the start pose, the
// nest with its drop-off bound, the food lamps and the food sites khepd found,
// every drop-off where khepd thought it was and (simulator) where the robot
// was, a zoom on the nest, a table of the drop-offs' errors in mm, a legend,
// a scale bar in metres and a title (world, mode, seed, mission time).
//
// The colours, symbols, widths and legend names are those of
// host/app/mission_palette.txt, the one palette khep-eval's plots read too.
// The PNG and the SVG are drawn by the same code through two painters, so
// they show the same things at the same pixel coordinates; both are
// deterministic (the same run gives the same bytes, and so does its replay).
//
// Picture scale: 4 px a centimetre (400 px/m) on the main map, less when the
// arena would be wider or taller than kMaxMapPx; the nest zoom at 1200 px/m,
// so a drop-off a few millimetres off shows apart from the nest centre.
#ifndef KHEP_HOST_APP_MISSION_PICTURE_HPP_
#define KHEP_HOST_APP_MISSION_PICTURE_HPP_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "khep/mapping/map_io.hpp"

namespace khep::app {

class Pipeline;

struct PicturePoint {
  double x_m = 0, y_m = 0;  // map frame
};

// A pose track thinned as it is read, so a picture of a run of any length
// holds at most kMaxPoints points: a point is kept when it is at least the
// current step from the last one kept; when the track fills, every other
// point is dropped and the step doubles. The newest point is always drawn.
class PictureTrack {
 public:
  static constexpr size_t kMaxPoints = 20000;
  static constexpr double kFirstStepM = 0.002;  // under a pixel at 400 px/m

  void Add(double x_m, double y_m);
  // The kept points and the newest one.
  std::vector<PicturePoint> Points() const;
  bool empty() const { return kept_.empty(); }

 private:
  std::vector<PicturePoint> kept_;
  PicturePoint newest_;
  bool newest_pending_ = false;
  double step_m_ = kFirstStepM;
};

struct PictureDropOff {
  double t_s = 0;  // mission time at the end of the drop-off pause
  double est_x_m = 0, est_y_m = 0;
  double est_nest_error_m = 0;  // khepd's estimate to the nest centre
  bool has_truth = false;       // the simulator's pose at t_s is known
  double true_x_m = 0, true_y_m = 0;
};

struct PictureLamp {
  double x_m = 0, y_m = 0;
  bool picked_up = false;  // the simulator logged a pick-up at it
};

struct PictureSite {
  double x_m = 0, y_m = 0;
  bool collected = false;  // picked up at least once
  // Its lamp's place as fixed for the localiser (task::FoodSite::landmark,
  // used with lamp_model.enabled), drawn as a ring of twice its spread.
  bool landmark = false;
  double landmark_x_m = 0, landmark_y_m = 0, landmark_sd_m = 0;
};

// Everything a picture shows. Plain data: GatherMissionPicture() fills it
// from a run or a replay, a test by hand.
struct MissionPicture {
  std::string world;  // the world's name; empty: none
  std::string mode;   // "localise, start known"
  std::string seed;   // the simulator's seed; empty: no simulator
  double mission_time_s = 0;
  std::optional<mapping::MapImage> known_map;
  std::optional<mapping::MapImage> built_map;  // khepd's grid, when it mapped anything
  // Where the IR pins the pose (SightClasses: 1 a wall alongside, 2 every
  // direction), drawn faint beneath the walls; localise and map-only runs.
  std::optional<mapping::MapImage> sight;
  std::vector<PicturePoint> estimate_track;
  std::vector<PicturePoint> true_track;
  bool has_truth = false;  // the simulator's true track was read
  bool has_start = false;
  double start_x_m = 0, start_y_m = 0, start_theta_rad = 0;
  bool has_nest = false;
  double nest_x_m = 0, nest_y_m = 0, nest_radius_m = 0;
  std::vector<PictureLamp> lamps;
  std::vector<PictureSite> sites;
  std::vector<PictureDropOff> drop_offs;
  bool has_mission = false;
  int food_delivered = 0;
};

// Where a run's picture takes what the pipeline does not hold.
struct PictureSources {
  std::string estimate_tum;  // the run's trajectory_estimate.tum
  std::string
      sim_dir;  // khep-sim's output folder (trajectory.tum, events.log, params.yaml); empty: none
};

// The picture of a run that has ended: world, mode, mission time, drop-offs
// and food sites from `pipeline`, the built map from `mapper`'s grid (the
// map-only post-pass, else the pipeline itself), the estimated track from
// sources.estimate_tum and, when sources.sim_dir holds them, the simulator's
// true track, the true pose at each drop-off, the lamps it saw picked up and
// its seed. Files that cannot be read leave their part out; each is named
// in *notes ("PATH: cannot read: not a regular file (no estimated track)")
// so the caller can say so. Reads only regular files, each up to its size
// when opened, line by line (lines over 4 KiB skipped): memory stays
// bounded whatever the run's length or the files hold.
MissionPicture GatherMissionPicture(const Pipeline& pipeline, const Pipeline& mapper,
                                    const PictureSources& sources, std::vector<std::string>* notes);

// The picture as SVG text (UTF-8, one element a line).
std::string MissionSvg(const MissionPicture& picture);

// The picture as RGB pixels, top row first.
struct RgbPicture {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // 3 bytes a pixel
};
RgbPicture MissionRaster(const MissionPicture& picture);

// Writes dir/mission.png and dir/mission.svg, each atomically (a reader sees
// the old file or the whole new one). False with *error naming the file and
// what failed ("DIR/mission.svg: rename failed: Is a directory") at the
// first failure.
bool WriteMissionPicture(const std::string& dir, const MissionPicture& picture, std::string* error);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_MISSION_PICTURE_HPP_
