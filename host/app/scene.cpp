#include "khep/app/scene.hpp"

#include <algorithm>
#include <cmath>

#include "khep/localisation/localiser.hpp"
#include "khep/mapping/mapper.hpp"
#include "khep/task/mission.hpp"

namespace khep::app {
namespace {

Pose2 Wrapped(Pose2 p) {
  p.theta_rad = WrapAngle(p.theta_rad);
  return p;
}

void AddEstimate(const Pipeline& p, Scene* s) {
  const NavEstimate& e = p.estimate();
  s->estimate.pose = Wrapped({e.x_m, e.y_m, e.theta_rad});
  s->estimate.sd_xy_m = e.sd_xy_m;
  s->estimate.sd_theta_rad = e.sd_theta_rad;
  s->estimate.confident = e.confident;
  s->estimate.from_filter = e.from_filter;
  const localisation::Localiser* loc = p.localiser();
  if (!loc || !e.from_filter) return;
  const localisation::Estimate& le = loc->estimate();
  s->estimate.cov_xx_m2 = static_cast<double>(le.cov_xx_um2) * 1e-12;
  s->estimate.cov_yy_m2 = static_cast<double>(le.cov_yy_um2) * 1e-12;
  s->estimate.cov_xy_m2 = static_cast<double>(le.cov_xy_um2) * 1e-12;
}

void AddParticles(const Pipeline& p, uint32_t cap, Scene* s) {
  const localisation::Localiser* loc = p.localiser();
  if (!loc) return;
  const localisation::ParticleSet& ps = loc->filter().particles();
  const size_t n = ps.size();
  s->particles_total = static_cast<uint32_t>(n);
  if (n == 0 || cap == 0) return;
  // Log-weights are base-2 Q16.16; normalise over the whole cloud so a
  // subsample's weights still read as shares of the full set.
  const int32_t best = *std::max_element(ps.log_w.begin(), ps.log_w.end());
  double sum = 0;
  for (size_t i = 0; i < n; i++) sum += std::exp2((ps.log_w[i] - best) / 65536.0);
  const size_t m = std::min<size_t>(n, cap);
  s->particles.reserve(m);
  for (size_t j = 0; j < m; j++) {
    const size_t i = j * n / m;  // a fixed stride: the same subsample for the same cloud
    SceneParticle q;
    q.pose = Wrapped(PoseFromFx(ps.pose(i)));
    q.weight = std::exp2((ps.log_w[i] - best) / 65536.0) / sum;
    s->particles.push_back(q);
  }
}

void AddBeams(const Pipeline& p, Scene* s) {
  const state::RobotState& rs = p.robot_state();
  const mapping::Mapper& mapper = p.mapper();
  const mapping::IrResponse& curve = mapper.curve();
  const int32_t max_range_um = mapper.params().ir.max_range_um;
  // The mapper's rule: a referred reading below the curve's value at max
  // range is "nothing within range".
  const int32_t raw_at_max = curve.RawAt(max_range_um);
  s->beam_max_range_m = max_range_um * 1e-6;
  const std::vector<localisation::IrSensorPose>& mounts = p.ir_mounts();
  const Pose2 at = s->estimate.pose;
  const double c = std::cos(at.theta_rad), sn = std::sin(at.theta_rad);
  for (int k = 0; k < kIrCount; k++) {
    SceneBeam& b = s->beams[k];
    b.raw = rs.ir_raw[k];
    b.referred = rs.ir_ref[k];
    b.ignored = (rs.ignored_mask >> k) & 1u;
    b.seen = !b.ignored && b.referred >= raw_at_max;
    b.range_m = (b.seen ? curve.DistanceAt(b.referred) : max_range_um) * 1e-6;
    if (static_cast<size_t>(k) >= mounts.size()) {
      b.from = b.to = {at.x_m, at.y_m};
      continue;
    }
    const double mx = mounts[k].x_um * 1e-6, my = mounts[k].y_um * 1e-6;
    const double heading = at.theta_rad + RadFromAngle32(mounts[k].theta);
    b.from = {at.x_m + c * mx - sn * my, at.y_m + sn * mx + c * my};
    b.to = {b.from.x_m + b.range_m * std::cos(heading), b.from.y_m + b.range_m * std::sin(heading)};
  }
}

void AddMission(const task::Mission& m, const SceneOptions& opt, Scene* s) {
  const std::vector<Point2>& path = m.path();
  s->path = path;
  const std::vector<bool>& stops = m.follower().stop_vertices();
  for (size_t i = 1; i + 1 < path.size() && i < stops.size(); i++) {
    if (stops[i]) s->corners.push_back(path[i]);
  }
  uint32_t cells_left = opt.max_frontier_cells;
  for (const control::Frontier& f : m.frontiers()) {
    SceneFrontier sf;
    sf.centroid = f.centroid;
    sf.length_m = f.length_m;
    for (const planning::Cell& cell : f.cells) {
      if (cells_left == 0) break;
      sf.cells.push_back(m.coverage().CentreOf(cell));
      cells_left--;
    }
    s->frontiers.push_back(std::move(sf));
  }
  for (const task::FoodSite& site : m.food().all()) {
    SceneFood f;
    f.id = site.id;
    f.position = site.position;
    f.carried = site.carried;
    f.pickups = site.pickups;
    f.misses = site.misses;
    f.found_ms = site.found_ms;
    s->food.push_back(f);
  }
  const task::Counters& c = m.counters();
  s->food_found = c.food_known;
  s->food_collected = c.pickups;
  s->food_carried = c.food_carried;
  s->food_delivered = c.food_delivered;
}

}  // namespace

Scene MakeScene(const Pipeline& p, const SceneOptions& options) {
  Scene s;
  s.t_ms = p.mission_t_ms();
  s.telemetry = p.telemetry();
  s.nav_mode = NavModeName(p.config().nav_mode);
  s.task = DriveModeName(p.config().drive_mode);
  s.mission_state = p.mission_state();
  s.mission_detail = p.relocalise_text();
  AddEstimate(p, &s);
  if (p.firmware_pose_valid()) s.firmware_odometry = Wrapped(PoseFromFx(p.firmware_pose()));
  s.dead_reckoning = Wrapped(p.robot_state().dead_reckoning);
  AddParticles(p, options.max_particles, &s);
  if (const task::Mission* m = p.mission()) AddMission(*m, options, &s);
  s.drop_offs = p.drop_offs();
  const WorldInfo& w = p.world();
  s.nest = {w.nest_x_m, w.nest_y_m};
  s.nest_radius_m = w.nest_radius_m;
  s.start = Wrapped({w.start_x_m, w.start_y_m, w.start_theta_rad});
  AddBeams(p, &s);
  s.built_map_version = BuiltMapVersion(p);
  return s;
}

const mapping::MapImage* KnownMap(const Pipeline& p) {
  return p.world().has_map ? &p.world().map : nullptr;
}

uint64_t BuiltMapVersion(const Pipeline& p) { return p.map_updates(); }

mapping::MapImage BuiltMapImage(const Pipeline& p) {
  const mapping::OccupancyGrid* g = p.grid();
  if (!g || p.map_updates() == 0) return {};
  mapping::OccupancyGrid::ImageOptions opt;
  opt.probability_scale = true;
  return g->ToMapImage(opt);
}

}  // namespace khep::app
