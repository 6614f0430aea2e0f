#include "khep/app/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "khep/app/ir_calibrate.hpp"
#include "khep/app/map_file.hpp"
#include "khep/log/export.hpp"
#include "khep/log/input_record.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/robot.h"

namespace khep::app {
namespace {

::khep_odom_params OdomParams(const Config& c) {
  ::khep_odom_params p;
  p.wheel_base_um = c.wheel_base_um;
  p.pulse_nm = c.pulse_nm;
  return p;
}

std::string PoseText(const PoseFx& p) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "x_mm=%.3f y_mm=%.3f heading_deg=%.3f", p.x_um / 1000.0,
                p.y_um / 1000.0, (p.theta >> 16) * (360.0 / 65536.0));
  return buf;
}

std::string TimeText(uint64_t t_ms) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%llu.%03u", static_cast<unsigned long long>(t_ms / 1000u),
                static_cast<unsigned>(t_ms % 1000u));
  return buf;
}

// The IR sensors' mounting poses (hardware sheet section 1, UNCERTAIN):
// the localiser's default (the Webots column) or Player's.
std::vector<localisation::IrSensorPose> IrPoses(IrGeometry g) {
  return g == IrGeometry::kPlayer ? localisation::PlayerIrSensorPoses()
                                  : localisation::KheperaIrSensorPoses();
}

std::vector<PoseFx> IrMounts(IrGeometry g) {
  std::vector<PoseFx> m;
  for (const localisation::IrSensorPose& p : IrPoses(g)) m.push_back({p.x_um, p.y_um, p.theta});
  return m;
}

state::TrackerConfig TrackerConfigFor(const Config& c, const WorldInfo& w) {
  state::TrackerConfig t;
  t.odom = OdomParams(c);
  t.start = {w.start_x_m, w.start_y_m, w.start_theta_rad};
  t.ir_curve_floor_raw = mapping::IrResponse().points().back().raw;
  return t;
}

control::WanderParams WanderParamsFor(const Config& c) {
  control::WanderParams w;
  w.threshold_raw = c.ir_threshold;
  w.cruise = c.cruise;
  w.turn = c.turn;
  return w;
}

task::MissionConfig MissionConfigFor(const Config& c, const WorldInfo& w) {
  task::MissionConfig m;
  m.drive.mm_per_pulse = c.pulse_nm * 1e-6;
  m.drive.wheel_base_m = c.wheel_base_um * 1e-6;
  m.nest.centre = {w.nest_x_m, w.nest_y_m};
  m.nest.radius_m = w.nest_radius_m;
  m.route.coastal.enabled = c.coastal;
  m.route.coastal.budget_m = c.coastal_budget_mm * 1e-3;
  m.route.coastal.nest_budget_m = c.coastal_nest_budget_mm * 1e-3;
  m.food_sensing.landmark_min_fixes = c.lamp_model.min_fixes;
  // A built map (--map): routes keep to the floor it saw (map_file.hpp).
  if (w.map_from_file) {
    m.route.costmap.unknown_cost = kBuiltMapUnknownCost;
    m.blacklist_arrived_unseen = true;  // unknown floor stays open (mission_types.hpp)
  }
  return m;
}

// Coastal planning's growth of the pose spread from the localiser's own
// motion model: each alpha's variance per update (the filter's random
// walk) times updates per metre or per radian.
void CoastalGrowthFrom(const localisation::LocaliserConfig& l, planning::CoastalParams* p) {
  const double trans_m = l.update_min_trans_um * 1e-6;
  const double rot_rad = l.update_min_rot_mdeg * 1e-3 * 3.14159265358979323846 / 180.0;
  p->trans_var_m2_per_m = l.motion.alpha3 / 65536.0 * trans_m;
  p->heading_var_rad2_per_m = l.motion.alpha2 / 65536.0 * trans_m;
  p->heading_var_rad2_per_rad = l.calibrated_alpha1 / 65536.0 * rot_rad;
}

}  // namespace

Pipeline::Pipeline(const Config& config, const WorldInfo& world)
    : config_(config),
      world_(world),
      tracker_(TrackerConfigFor(config, world)),
      mapper_(config.map_resolution_mm * 1000, IrMounts(config.ir_geometry)),
      wander_(WanderParamsFor(config)) {
  const NavMode mode = config_.nav_mode;
  const bool wants_known_map = mode == NavMode::kLocalise || mode == NavMode::kMapOnly;
  map_then_mission_ = mode == NavMode::kSlam && config_.drive_mode == DriveMode::kMission;
  if (map_then_mission_ && world_.path.empty()) {
    throw ConfigError(
        "--mode slam --task mission maps the arena, then collects food: it needs a world for the "
        "start pose and the nest (give --world W or --sim W)");
  }
  if ((wants_known_map || config_.drive_mode == DriveMode::kMission) && !world_.has_map) {
    throw ConfigError(std::string(wants_known_map ? "--mode " : "--task ") +
                      (wants_known_map ? NavModeName(mode) : "mission") +
                      " needs a world with a map (give --world W or --sim W)" +
                      (world_.path.empty() ? std::string() : "; " + world_.path + " has none"));
  }
  if (config_.start == StartKind::kUnknown && !wants_known_map) {
    throw ConfigError(std::string("--start unknown: global localisation needs the known map "
                                  "(--mode localise or map-only), not --mode ") +
                      NavModeName(mode));
  }
  loc_config_.filter.seed = config_.filter_seed;
  loc_config_.gate_injection_on_scan = true;  // no injection from scans of open floor
  loc_config_.ir.sensors = IrPoses(config_.ir_geometry);
  ApplyIrModelTo(config_.ir_model, &loc_config_);
  loc_config_.lamp = config_.lamp_model.params;
  // A built map (--map) leaves unseen floor unknown (beam_map.hpp).
  loc_config_.beam_map.unknown_is_floor = world_.map_from_file;
  loc_config_.beam_map.close_wall_gaps = world_.map_from_file;
  if (wants_known_map) {
    try {
      loc_ = std::make_unique<localisation::Localiser>(mapping::ToCellMap(world_.map), loc_config_);
      sight_ = std::make_unique<localisation::Localisability>(loc_->beam_map(), loc_->ir_model());
    } catch (const std::exception& e) {
      throw ConfigError(world_.map_path + ": the localiser cannot use this map: " + e.what());
    }
    if (config_.start == StartKind::kKnown) {
      loc_->StartAt({UmFromM(world_.start_x_m), UmFromM(world_.start_y_m),
                     Angle32FromRad(world_.start_theta_rad)});
    } else {
      loc_->StartGlobal();
    }
  }
  if (mode == NavMode::kSlam) {
    slam::SlamParams sp;
    sp.particles = static_cast<uint32_t>(config_.slam_particles);
    sp.seed = config_.filter_seed;
    sp.resolution_um = config_.map_resolution_mm * 1000;
    sp.beam = loc_config_.ir;  // sensor poses and the ir_model's noise
    try {
      slam_ = std::make_unique<slam::RbpfSlam>(sp, mapping::IrResponse(loc_config_.ir_curve));
    } catch (const std::exception& e) {
      throw ConfigError(std::string("--mode slam: ") + e.what());
    }
    slam_->Start({UmFromM(world_.start_x_m), UmFromM(world_.start_y_m),
                  Angle32FromRad(world_.start_theta_rad)});
  }
  next_rebuild_ms_ = static_cast<uint64_t>(config_.baseline_map_period_s) * 1000u;
  // Slam's mission starts on the map it builds (EndMapping).
  if (config_.drive_mode == DriveMode::kMission && !map_then_mission_) StartMission();
  if (config_.drive_mode == DriveMode::kCalibrate) {
    calibration_ = std::make_unique<IrCalibrationRoutine>(config_, world_);
  }
  if (config_.drive_mode == DriveMode::kExplore || map_then_mission_) {
    control::DriveParams drive;
    drive.mm_per_pulse = config_.pulse_nm * 1e-6;
    drive.wheel_base_m = config_.wheel_base_um * 1e-6;
    explorer_ = std::make_unique<control::Explorer>(config_.explore.params, drive);
    if (mode == NavMode::kMapOnly) {
      explore_map_ = std::make_unique<mapping::Mapper>(config_.map_resolution_mm * 1000,
                                                       IrMounts(config_.ir_geometry));
    }
  }
  est_.x_m = world_.start_x_m;
  est_.y_m = world_.start_y_m;
  est_.theta_rad = world_.start_theta_rad;
  est_.confident = !loc_;
  if (loc_) TakeLocaliserStart();
}

void Pipeline::TakeLocaliserStart() {
  const localisation::Estimate& e = loc_->estimate();
  est_.particles = e.particles;
  est_.confident = e.confident;
  est_.from_filter = true;
  est_.stage = localisation::SearchStageName(e.stage);
  hyp_ = mode_finder_.Find(loc_->filter().particles());
  hyp_version_++;
}

Pipeline::~Pipeline() = default;

void Pipeline::StartMission() {
  task::MissionConfig mc = MissionConfigFor(config_, world_);
  CoastalGrowthFrom(loc_config_, &mc.route.coastal);
  mission_ = std::make_unique<task::Mission>(mc, world_.map);
  if (sight_)
    mission_->SetSightLayer(
        planning::SightLayerOf(*sight_, localisation::Localisability::kUnconstrained));
  // Not on baseline-2016's localiser, which is rebuilt (and its table with it).
  if (loc_ && config_.nav_mode != NavMode::kBaseline2016) {
    mission_->SetSplitModel(&loc_->beam_map(), loc_config_.ir.sensors);
  }
}

bool Pipeline::MappingOver(const state::RobotState& s) const {
  return explorer_->done() || s.t_ms >= static_cast<uint64_t>(config_.slam_map_time_s) * 1000u;
}

void Pipeline::EndMapping(const state::RobotState& s) {
  MappingEnd end;
  end.t_ms = s.t_ms;
  end.reason = explorer_->done()
                   ? "exploration done: " + explorer_->end_reason()
                   : "mapping time of " + std::to_string(config_.slam_map_time_s) + " s reached";
  end.slam_updates = slam_->updates();
  end.sd_xy_m = est_.sd_xy_m;
  end.sd_theta_rad = est_.sd_theta_rad;
  frozen_grid_ = std::make_unique<mapping::OccupancyGrid>(slam_->best_map());
  slam_.reset();  // the particles' maps: the frozen copy keeps the tiles it shares
  // The map's observed cells, grown to cover the nest and the robot (as
  // unknown floor where unseen) so that both lie on the map the mission
  // plans on, with a margin of a body radius.
  const mapping::OccupancyGrid& g = *frozen_grid_;
  mapping::CellBounds b = g.KnownBounds();
  auto cover = [&](double x_m, double y_m, double r_m) {
    for (int sx = -1; sx <= 1; sx += 2) {
      for (int sy = -1; sy <= 1; sy += 2) {
        const mapping::CellIndex c = g.CellAt(UmFromM(x_m + sx * r_m), UmFromM(y_m + sy * r_m));
        if (b.empty()) b = {c.x, c.y, c.x, c.y};
        b.min_x = std::min(b.min_x, c.x);
        b.min_y = std::min(b.min_y, c.y);
        b.max_x = std::max(b.max_x, c.x);
        b.max_y = std::max(b.max_y, c.y);
      }
    }
  };
  constexpr double kMarginM = 0.035;
  cover(world_.nest_x_m, world_.nest_y_m, world_.nest_radius_m + kMarginM);
  cover(est_.x_m, est_.y_m, kMarginM);
  slam_map_ = g.ToMapImage(mapping::OccupancyGrid::ImageOptions(), b);
  // From here on as `khepd run --map` on that image (map_file.hpp).
  world_.map = slam_map_;
  world_.map_path = "slam_map.yaml";
  world_.map_from_file = true;
  loc_config_.beam_map.unknown_is_floor = true;
  loc_config_.beam_map.close_wall_gaps = true;
  localisation::LocaliserConfig start = loc_config_;
  // The cloud as wide as the SLAM particles' (per axis), at least a few
  // millimetres and degrees so that it can still move onto the map's walls.
  start.start_sd_xy_um = std::max<int32_t>(
      3000, static_cast<int32_t>(std::lround(est_.sd_xy_m * 1e6 / std::sqrt(2.0))));
  start.start_sd_theta_mdeg = std::max<int32_t>(
      2000, static_cast<int32_t>(std::lround(est_.sd_theta_rad * 180.0 / kPi * 1000.0)));
  try {
    loc_ = std::make_unique<localisation::Localiser>(mapping::ToCellMap(world_.map), start);
    sight_ = std::make_unique<localisation::Localisability>(loc_->beam_map(), loc_->ir_model());
    loc_->StartAt({UmFromM(est_.x_m), UmFromM(est_.y_m), Angle32FromRad(est_.theta_rad)});
    tracker_.ResetExtrapolation();
    StartMission();
  } catch (const std::exception& e) {
    // Nothing throws past construction: the run ends here (finished()).
    loc_.reset();
    sight_.reset();
    mission_.reset();
    end.failure = std::string("the localiser cannot use the map slam built: ") + e.what();
  }
  mapping_end_ = std::move(end);
  if (loc_) TakeLocaliserStart();
}

void Pipeline::Digest(const link::Message& m) {
  uint8_t buf[KHEP_MAX_PAYLOAD + 9];
  buf[0] = link::IdOf(m);
  for (int i = 0; i < 8; i++) {
    buf[1 + i] = static_cast<uint8_t>(mission_t_ms() >> (8 * i));
  }
  size_t n = 9 + link::PackPayload(m, buf + 9);
  for (size_t i = 0; i < n; i++) {
    digest_ = (digest_ ^ buf[i]) * 1099511628211ull;  // FNV-1a 64
  }
}

void Pipeline::OnEvent(const link::LinkEvent& e, std::vector<link::Message>* out) {
  if (const auto* up = std::get_if<link::SessionUp>(&e)) {
    session_up_ = true;
    protocol_ = up->protocol;
    sessions_++;
    if (up->protocol == link::Protocol::kBinary && up->info.period_ms) {
      tracker_.SetPeriod(up->info.period_ms);
    }
    if (up->protocol == link::Protocol::kStock) {
      tracker_.OnStockSession();
    }
    have_cmd_ = false;  // the robot may have stopped: command again at once
    return;
  }
  if (std::holds_alternative<link::SessionDown>(e)) {
    session_up_ = false;
    downs_++;
    return;
  }
  const auto& rx = std::get<link::Received>(e);
  if (!session_up_) {
    return;  // frames before the handshake completed carry no decision
  }
  if (const auto* t = std::get_if<::khep_telemetry>(&rx.message)) {
    OnTelemetry(*t, rx.stock, out);
  } else if (const auto* a = std::get_if<::khep_ambient>(&rx.message)) {
    tracker_.OnAmbient(*a);
  } else if (const auto* f = std::get_if<::khep_fault>(&rx.message)) {
    faults_++;
    if (f->code == KHEP_FAULT_WATCHDOG) watchdog_faults_++;
  }
}

void Pipeline::OnTelemetry(const ::khep_telemetry& t, bool stock, std::vector<link::Message>* out) {
  // State, localiser, mapper, behaviour and command (see the header).
  const state::RobotState& s = tracker_.OnTelemetry(t, stock, WallExpectedMask());
  WriteTracks(t, stock, s);
  Localise(s);
  WriteEstimate();
  Map(s);
  Decide(s, out);
}

void Pipeline::WriteTracks(const ::khep_telemetry& t, bool stock, const state::RobotState& s) {
  if (host_tum_) {
    const Pose2& p = s.dead_reckoning;
    log::WriteTumLine(*host_tum_, s.t_ms, UmFromM(p.x_m), UmFromM(p.y_m),
                      Angle16FromRad(p.theta_rad));
  }
  if (firmware_tum_ && !stock) {
    log::WriteTumLine(*firmware_tum_, s.t_ms, t.x_um, t.y_um, t.heading);
  }
}

void Pipeline::WriteEstimate() {
  if (estimate_tum_) {
    log::WriteTumLine(*estimate_tum_, mission_t_ms(), UmFromM(est_.x_m), UmFromM(est_.y_m),
                      Angle16FromRad(est_.theta_rad));
  }
  if (estimate_csv_) {
    char buf[224];
    // modes: as relocalisation counts them (at least split.min_share_q16).
    const int modes = loc_ ? hyp_.CountAtLeast(localisation::SplitMotionParams{}.min_share_q16) : 0;
    std::snprintf(buf, sizeof(buf), "%s,%.6f,%.6f,%.6f,%.6f,%.6f,%u,%d,%s,%d\n",
                  TimeText(mission_t_ms()).c_str(), est_.x_m, est_.y_m, est_.theta_rad,
                  est_.sd_xy_m, est_.sd_theta_rad, est_.particles, est_.confident ? 1 : 0,
                  est_.stage, modes);
    *estimate_csv_ << buf;
  }
}

// Bit k: the map, at the confident estimate in use, has a wall within
// kWallExpectedUm in front of sensor k (the IR health monitor's evidence
// that a sensor reading nothing should see something: a wall at 40 mm
// reflects about 110 counts, 55 at the sheet's lowest gain, far above the
// floor noise). 0 without a filter. The estimate is the previous
// TELEMETRY's: the monitor runs before this one's localiser update.
uint8_t Pipeline::WallExpectedMask() const {
  if (!loc_ || !est_.from_filter || !est_.confident) return 0;
  constexpr int32_t kWallExpectedUm = 40000;
  const double c = std::cos(est_.theta_rad), s = std::sin(est_.theta_rad);
  const uint32_t th_a32 = Angle32FromRad(est_.theta_rad);
  const std::vector<localisation::IrSensorPose>& mounts = loc_config_.ir.sensors;
  uint8_t mask = 0;
  for (size_t k = 0; k < mounts.size() && k < static_cast<size_t>(kIrCount); k++) {
    const double mx = mounts[k].x_um * 1e-6, my = mounts[k].y_um * 1e-6;
    const int32_t r =
        loc_->beam_map().Range(UmFromM(est_.x_m + c * mx - s * my),
                               UmFromM(est_.y_m + s * mx + c * my), th_a32 + mounts[k].theta);
    if (r != localisation::BeamMap::kNoHit && r <= kWallExpectedUm) {
      mask = static_cast<uint8_t>(mask | (1u << k));
    }
  }
  return mask;
}

void Pipeline::Localise(const state::RobotState& s) {
  if (config_.nav_mode == NavMode::kBaseline2016 && s.t_ms >= next_rebuild_ms_) {
    next_rebuild_ms_ = s.t_ms + static_cast<uint64_t>(config_.baseline_map_period_s) * 1000u;
    RebuildBaselineLocaliser();
  }
  if (slam_) {
    UpdateSlam(s);
    return;
  }
  if (!loc_) {
    // Dead reckoning from the start pose.
    est_.x_m = s.dead_reckoning.x_m;
    est_.y_m = s.dead_reckoning.y_m;
    est_.theta_rad = s.dead_reckoning.theta_rad;
    est_.sd_xy_m = est_.sd_theta_rad = 0;
    est_.particles = 0;
    est_.confident = true;
    est_.from_filter = false;
    return;
  }
  // Raw readings: the localiser tracks each sensor's floor itself, against
  // the map (IrFloorParams), better than a lower envelope can.
  loc_->SetIgnoredSensors(s.ignored_mask);
  const localisation::Pose odom{s.odom.x_um, s.odom.y_um, s.odom.theta};
  const bool ran = loc_->Update(static_cast<uint32_t>(s.t_ms), odom, s.ir_raw.data(), kIrCount);
  if (s.has_ambient && config_.lamp_model.enabled) {
    // The lamps found so far whose place was fixed on confident estimates
    // (task::FixLandmark); none: the update changes nothing. The particles
    // stay at the last correction's odometry, so `ran` anchors as before.
    std::vector<localisation::LampLandmark> lamps;
    if (mission_) {
      for (const task::FoodSite& f : mission_->food().all()) {
        if (f.landmark_ready)
          lamps.push_back(
              {UmFromM(f.landmark.x_m), UmFromM(f.landmark.y_m), UmFromM(f.landmark_sd_m)});
      }
    }
    loc_->SetLamps(lamps);
    loc_->UpdateLamps(s.ambient.data(), kIrCount);
  }
  const localisation::Estimate& e = loc_->estimate();
  if (ran) {
    hyp_ = mode_finder_.Find(loc_->filter().particles());
    hyp_version_++;
  }
  const Pose2& now = tracker_.Extrapolate({e.mean.x_um, e.mean.y_um, e.mean.theta}, ran);
  est_.x_m = now.x_m;
  est_.y_m = now.y_m;
  est_.theta_rad = now.theta_rad;
  est_.sd_xy_m =
      std::sqrt(static_cast<double>(std::max<int64_t>(0, e.cov_xx_um2 + e.cov_yy_um2))) * 1e-6;
  est_.sd_theta_rad =
      std::sqrt(static_cast<double>(std::max<int64_t>(0, e.var_theta_urad2))) * 1e-6;
  est_.particles = e.particles;
  est_.confident = e.confident;
  est_.from_filter = true;
  est_.stage = localisation::SearchStageName(e.stage);
}

void Pipeline::UpdateSlam(const state::RobotState& s) {
  // The referred readings, as the mapper takes them: each sensor's floor
  // removed (the tracker's lower envelope; there is no map to track it
  // against), the curve's put back.
  const localisation::Pose odom{s.odom.x_um, s.odom.y_um, s.odom.theta};
  const bool ran = slam_->Update(odom, s.ir_ref.data(), kIrCount, s.ignored_mask);
  const slam::SlamEstimate& e = slam_->estimate();
  const Pose2& now = tracker_.Extrapolate({e.mean.x_um, e.mean.y_um, e.mean.theta}, ran);
  est_.x_m = now.x_m;
  est_.y_m = now.y_m;
  est_.theta_rad = now.theta_rad;
  est_.sd_xy_m = e.spread_um * 1e-6;
  est_.sd_theta_rad =
      std::sqrt(static_cast<double>(std::max<int64_t>(0, e.var_theta_urad2))) * 1e-6;
  est_.particles = static_cast<uint32_t>(slam_->particles().size());
  est_.confident = true;
  est_.from_filter = true;
  est_.stage = "slam";
}

void Pipeline::RebuildBaselineLocaliser() {
  // The 2016 system: AMCL given the map its own mapper built from AMCL's
  // poses. A new map restarts the filter around the current estimate.
  mapping::OccupancyGrid::ImageOptions opt;
  const mapping::MapImage img = mapper_.grid().ToMapImage(opt);
  if (img.width == 0 || img.height == 0) return;
  std::unique_ptr<localisation::Localiser> fresh;
  try {
    fresh = std::make_unique<localisation::Localiser>(mapping::ToCellMap(img), loc_config_);
  } catch (const std::exception&) {
    return;  // no free space yet: keep what there is
  }
  fresh->StartAt({UmFromM(est_.x_m), UmFromM(est_.y_m), Angle32FromRad(est_.theta_rad)});
  if (loc_) loc_updates_before_ += loc_->updates();
  loc_ = std::move(fresh);
  tracker_.ResetExtrapolation();
  loc_rebuilds_++;
}

void Pipeline::Map(const state::RobotState& s) {
  Pose2 pose{est_.x_m, est_.y_m, est_.theta_rad};
  if (explore_map_ && est_.confident) explore_map_->Update(pose, s.ir_ref.data(), s.ignored_mask);
  switch (config_.nav_mode) {
    case NavMode::kMapOnly: {
      TruePose p;
      if (!truth_ || !truth_->At(static_cast<double>(s.t_ms) / 1000.0, &p)) return;
      pose = {p.x_m, p.y_m, p.theta_rad};
      break;
    }
    case NavMode::kLocalise:
      if (!est_.confident) return;  // a map from a pose the filter doubts is worse than none
      break;
    case NavMode::kDeadReckoning:
    case NavMode::kBaseline2016:
      break;
    case NavMode::kSlam:
      return;  // each particle maps from its own pose (UpdateSlam)
  }
  mapper_.Update(pose, s.ir_ref.data(), s.ignored_mask);
}

void Pipeline::Send(int left, int right, bool every_step, std::vector<link::Message>* out) {
  left = std::clamp(left, -127, 127);
  right = std::clamp(right, -127, 127);
  bool changed = !have_cmd_ || left != cmd_left_ || right != cmd_right_;
  bool due = every_step || !have_cmd_ ||
             mission_t_ms() - cmd_t_ms_ >= static_cast<uint64_t>(config_.command_period_ms);
  if (!changed && !due) {
    return;
  }
  ::khep_set_speed s{};
  s.left = static_cast<int16_t>(left);
  s.right = static_cast<int16_t>(right);
  link::Message msg(s);
  out->push_back(msg);
  Digest(msg);
  commands_++;
  have_cmd_ = true;
  cmd_left_ = s.left;
  cmd_right_ = s.right;
  cmd_t_ms_ = mission_t_ms();
}

bool Pipeline::finished() const {
  if (map_then_mission_) return mapping_end_ && !mapping_end_->failure.empty();
  return (calibration_ && calibration_->done()) || (explorer_ && explorer_->done());
}

std::string Pipeline::finished_note() const {
  if (mapping_end_ && !mapping_end_->failure.empty())
    return "mapping ended (" + mapping_end_->reason + "), no mission: " + mapping_end_->failure;
  if (explorer_ && explorer_->done()) return "exploration done: " + explorer_->end_reason();
  return "calibration routine done";
}

void Pipeline::OnKeyPress() {
  key_presses_++;
  if (mission_) keys_pending_++;
}

void Pipeline::SetPaused(bool paused) {
  if (paused && !paused_) pauses_++;
  paused_ = paused;
}

bool Pipeline::OnOperatorKey(uint8_t key) {
  switch (key) {
    case log::kFoodKey:
      OnKeyPress();
      return true;
    case log::kPauseKey:
      SetPaused(true);
      return true;
    case log::kResumeKey:
      SetPaused(false);
      return true;
    default:
      return false;
  }
}

void Pipeline::Decide(const state::RobotState& s, std::vector<link::Message>* out) {
  if (paused_) {
    Send(0, 0, mission_ != nullptr || calibration_ != nullptr, out);
    return;
  }
  if (map_then_mission_ && !mapping_end_ && MappingOver(s)) {
    EndMapping(s);
    Send(0, 0, true, out);  // the wheels stop at the switch
    return;
  }
  if (mission_) {
    StepMission(s, out);
    return;
  }
  if (mapping_end_) {
    Send(0, 0, true, out);  // no mission on the built map (finished())
    return;
  }
  if (calibration_) {
    // Every step, as a mission's: the simulator's fast mode waits for it.
    const IrCalibrationRoutine::Command c =
        calibration_->Step(s.t_ms, s.dead_reckoning, s.ir_raw.data(), kIrCount);
    state_name_ = calibration_->phase_name();
    Send(c.left, c.right, true, out);
    return;
  }
  if (explorer_) {
    StepExplore(s, out);
    return;
  }
  control::WanderCommand c;
  if (config_.drive_mode == DriveMode::kWander) c = wander_.Step(s.ir.data());
  Send(c.left, c.right, false, out);
}

void Pipeline::StepExplore(const state::RobotState& s, std::vector<link::Message>* out) {
  control::ExploreInputs in;
  in.t_ms = static_cast<uint32_t>(s.t_ms);
  in.left_pulses = s.left_pulses;
  in.right_pulses = s.right_pulses;
  for (int i = 0; i < kIrCount; i++) in.ir[i] = s.ir[i];
  in.ir_signal = s.ir_signal;
  in.pose = {est_.x_m, est_.y_m, est_.theta_rad};
  in.pose_trusted = est_.confident;
  // The joint pose-and-map uncertainty that makes the explorer close a
  // loop: in slam mode how far the particles disagree (SlamEstimate::
  // spread_um); no other mode has one (0).
  in.uncertainty_mm = slam_ ? slam_->estimate().spread_um / 1000.0 : 0;
  const control::WheelCommand c = explorer_->Step(in, explore_grid());
  state_name_ = control::ToString(explorer_->phase());
  // Every step, as a mission's: the limiter ramps the command each step.
  Send(c.left, c.right, true, out);
}

void Pipeline::StepMission(const state::RobotState& s, std::vector<link::Message>* out) {
  task::Inputs in;
  in.t_ms = static_cast<uint32_t>(s.t_ms);
  in.left_pulses = s.left_pulses;
  in.right_pulses = s.right_pulses;
  for (int i = 0; i < kIrCount; i++) in.ir[i] = s.ir[i];
  in.ir_signal = s.ir_signal;
  in.has_ambient = s.has_ambient;
  for (int i = 0; i < kIrCount; i++) in.ambient[i] = s.ambient[i];
  in.estimate.pose = {est_.x_m, est_.y_m, est_.theta_rad};
  in.estimate.covariance[0] = in.estimate.covariance[4] = est_.sd_xy_m * est_.sd_xy_m / 2;
  in.estimate.covariance[8] = est_.sd_theta_rad * est_.sd_theta_rad;
  in.estimate.confident = est_.confident;
  if (loc_) {
    in.hypotheses = hyp_;
    in.hypotheses_version = hyp_version_;
  }
  if (keys_pending_) {
    in.key_press = true;
    keys_pending_--;
  }
  const task::Outputs o = mission_->Step(in);
  state_name_ = o.state_name;
  if (o.drop_off) {
    DropOffRecord r;
    r.t_ms = s.t_ms;
    r.est_x_m = o.drop_off->pose.x_m;
    r.est_y_m = o.drop_off->pose.y_m;
    r.est_nest_distance_m = o.drop_off->nest_distance_m;
    r.food = o.drop_off->food;
    r.round = o.drop_off->round;
    drop_offs_.push_back(r);
  }
  NoteReturnEvents(s.t_ms, o.counters);
  NoteRelocalise(s.t_ms, o.relocalise);
  const bool following =
      o.follow == control::FollowMode::kTrack || o.follow == control::FollowMode::kFinal;
  if (following) {
    const uint64_t until_ms = s.t_ms + tracker_.period_ms();
    if (following_now_ && !following_.empty()) {
      following_.back().second = until_ms;
    } else {
      following_.emplace_back(s.t_ms, until_ms);
    }
  }
  following_now_ = following;
  // Every step: the mission's limiter ramps the command each step, and
  // the simulator's fast mode waits for an answer to every TELEMETRY.
  Send(o.wheels.left, o.wheels.right, true, out);
}

void Pipeline::NoteReturnEvents(uint64_t t_ms, const task::Counters& c) {
  const task::Counters& b = last_counters_;
  auto note = [&](int n, const char* kind, int number) {
    for (int i = 0; i < n; i++) {
      if (return_events_.size() < kMaxReturnEvents) {
        return_events_.push_back({t_ms, kind, number});
      } else {
        return_events_not_kept_++;
      }
    }
  };
  // In the order they can happen within one step: a return ends (and the
  // next round may start the next one at once).
  note(c.return_retries - b.return_retries, "retried", b.returns_started);
  note(c.returns_completed - b.returns_completed, "completed", b.returns_started);
  note(c.returns_abandoned - b.returns_abandoned, "abandoned", b.returns_started);
  for (int k = b.returns_started; k < c.returns_started; k++) note(1, "started", k + 1);
  last_counters_ = c;
}

void Pipeline::NoteRelocalise(uint64_t t_ms, const std::optional<task::RelocaliseStatus>& r) {
  if (!r) {
    relocalise_text_.clear();
    return;
  }
  if (r->planned) {
    if (plans_.size() < kMaxRelocalisePlans) {
      plans_.push_back({t_ms, r->plan_modes, r->split, r->turn_mdeg, r->split_q8, r->length_um});
    } else {
      plans_not_kept_++;
    }
  }
  char buf[160];
  if (r->plan_modes >= 2 && r->split) {
    std::snprintf(buf, sizeof(buf), "%d modes; %s: turn %+d deg, to the first wall (split %.1f)",
                  r->modes, r->phase, static_cast<int>(std::lround(r->turn_mdeg / 1000.0)),
                  r->split_q8 / 256.0);
  } else if (r->plan_modes >= 2) {
    std::snprintf(buf, sizeof(buf), "%d modes; no motion splits them by IR: %s", r->modes,
                  r->phase);
  } else {
    std::snprintf(buf, sizeof(buf), "%d mode%s; %s", r->modes, r->modes == 1 ? "" : "s", r->phase);
  }
  relocalise_text_ = buf;
}

std::string Pipeline::Summary() const {
  std::ostringstream o;
  char buf[160];
  o << "telemetry: " << tracker_.telemetry() << "\n";
  o << "ambient: " << tracker_.ambient_frames() << "\n";
  o << "mission_time_ms: " << mission_t_ms() << "\n";
  o << "sessions: " << sessions_ << "\n";
  o << "session_downs: " << downs_ << "\n";
  o << "robot_restarts: " << tracker_.restarts() << "\n";
  o << "odometry_jumps: " << tracker_.dead_reckoning().jumps() << "\n";
  o << "faults: " << faults_ << " (watchdog " << watchdog_faults_ << ")\n";
  o << "commands: " << commands_ << "\n";
  std::snprintf(buf, sizeof(buf), "0x%016llx", static_cast<unsigned long long>(digest_));
  o << "command_digest: " << buf << "\n";
  o << "key_presses: " << key_presses_ << "\n";
  if (pauses_)
    o << "operator_pauses: " << pauses_ << (paused_ ? " (paused at the end)" : "") << "\n";
  o << "robot_constants: wheel_base_um=" << config_.wheel_base_um
    << " pulse_nm=" << config_.pulse_nm << "\n";
  o << "mode: " << NavModeName(config_.nav_mode) << "\n";
  o << "start: " << StartKindName(config_.start) << "\n";
  o << "task: " << DriveModeName(config_.drive_mode) << "\n";
  o << "world: " << (world_.path.empty() ? std::string("none") : world_.name) << "\n";
  const PoseFx h = host_pose();
  o << "host_pose: " << PoseText(h) << "\n";
  if (firmware_pose_valid()) {
    const PoseFx fw = firmware_pose();
    o << "firmware_pose: " << PoseText(fw) << "\n";
    double dx = (h.x_um - static_cast<double>(fw.x_um)) / 1000.0;
    double dy = (h.y_um - static_cast<double>(fw.y_um)) / 1000.0;
    std::snprintf(buf, sizeof(buf), "%.3f", std::sqrt(dx * dx + dy * dy));
    o << "host_minus_firmware_mm: " << buf << "\n";
  } else {
    o << "firmware_pose: none (stock protocol)\n";
  }
  std::snprintf(buf, sizeof(buf),
                "x_m=%.4f y_m=%.4f theta_deg=%.2f sd_xy_mm=%.1f sd_theta_deg=%.2f", est_.x_m,
                est_.y_m, est_.theta_rad * 180.0 / kPi, est_.sd_xy_m * 1e3,
                est_.sd_theta_rad * 180.0 / kPi);
  o << "estimate: " << buf << " particles=" << est_.particles
    << " confident=" << (est_.confident ? "yes" : "no") << "\n";
  o << "localiser_updates: " << localiser_updates() << "\n";
  if (loc_) {
    // How the losses ended (localisation/README.md, "Kidnap, global start
    // and a lost robot"): searched near the estimate first, recovered there,
    // or searched over the whole map.
    const localisation::RecoveryCounts& r = loc_->filter().recovery();
    o << "localiser_recovery: local_searches=" << r.local_searches
      << " slides_recovered=" << r.slides_recovered << " global_searches=" << r.global_searches
      << " stage=" << localisation::SearchStageName(loc_->filter().stage()) << "\n";
    // The lamp update (localisation/lamp_model.hpp): how often it weighted
    // the particles, and the lamps it used at the end.
    o << "lamp_updates: " << loc_->lamp_updates() << "\n";
    o << "lamp_landmarks: " << loc_->lamp_model().lamp_count() << "\n";
  }
  if (loc_ && loc_config_.odom_calibration.enabled) {
    // The online odometry calibration's fit (localisation/odom_calibration.hpp).
    const localisation::OdomCalibration& c = loc_->odom_calibration();
    std::snprintf(buf, sizeof(buf),
                  "turn_scale=%.4f drift_deg_per_m=%.2f equations=%u rejected=%u "
                  "distance_scale=%.4f distance_applied=%.4f distance_equations=%u "
                  "distance_rejected=%u",
                  c.rot_q16() / 65536.0, c.drift_urad_per_m() * 1e-6 * 180.0 / kPi, c.equations(),
                  c.rejected(), c.dist_q16() / 65536.0, c.DistanceQ16() / 65536.0,
                  c.dist_equations(), c.dist_rejected());
    o << "odom_calibration: " << buf << "\n";
  }
  if (config_.nav_mode == NavMode::kBaseline2016) {
    o << "localiser_rebuilds: " << loc_rebuilds_ << "\n";
  }
  o << "map_updates: " << map_updates() << "\n";
  if (map_then_mission_) {
    // Both phases of --mode slam --task mission: how mapping ended, then
    // the mission's figures below.
    o << "mapping_time_budget_s: " << config_.slam_map_time_s << "\n";
    if (const MappingEnd* m = mapping_end()) {
      o << "mapping_end_s: " << TimeText(m->t_ms) << "\n";
      o << "mapping_end: " << m->reason << "\n";
      size_t unknown = 0;
      for (uint8_t v : slam_map_.cells) unknown += v == mapping::kMapUnknown;
      std::snprintf(buf, sizeof(buf),
                    "%d x %d cells of %.0f mm, %.1f %% unknown; localiser start sd_xy_mm=%.1f "
                    "sd_theta_deg=%.2f",
                    slam_map_.width, slam_map_.height, slam_map_.resolution_m * 1e3,
                    slam_map_.cells.empty() ? 100.0 : 100.0 * unknown / slam_map_.cells.size(),
                    m->sd_xy_m * 1e3, m->sd_theta_rad * 180.0 / kPi);
      o << "slam_map: " << buf << "\n";
      if (!m->failure.empty()) o << "mapping_failure: " << m->failure << "\n";
    } else {
      o << "mapping_end: none (still mapping at the end of the run)\n";
    }
  }
  {
    const IrHealthMonitor& health = ir_health();
    // IR health: per sensor stuck/dead flags, recoveries, time flagged.
    uint32_t stuck = 0, dead = 0, rec = 0;
    std::string per;
    for (int k = 0; k < kIrCount; k++) {
      stuck += health.stuck_flags(k);
      dead += health.dead_flags(k);
      rec += health.recoveries(k);
      if (health.stuck_flags(k) + health.dead_flags(k) == 0) continue;
      std::snprintf(buf, sizeof(buf), " %d:stuck=%u,dead=%u,recovered=%u,flagged_s=%s,now=%s", k,
                    health.stuck_flags(k), health.dead_flags(k), health.recoveries(k),
                    TimeText(health.flagged_ms(k)).c_str(), IrFaultName(health.fault(k)));
      per += buf;
    }
    o << "ir_health: stuck " << stuck << ", dead " << dead << ", recovered " << rec
      << ", ignored_now 0x" << std::hex << static_cast<unsigned>(health.ignored_mask()) << std::dec
      << per << "\n";
    for (const IrHealthEvent& e : health.events())
      o << "ir_health_event: " << IrHealthEventText(e) << "\n";
  }
  if (explorer_) {
    const control::ExploreCounters& c = explorer_->counters();
    o << "explore_phase: " << control::ToString(explorer_->phase())
      << (explorer_->done() ? " (" + explorer_->end_reason() + ")" : std::string()) << "\n";
    std::snprintf(buf, sizeof(buf),
                  "wall_follows=%d loops_closed=%d legs=%d seen=%d arrived=%d timed_out=%d "
                  "blocked=%d blacklisted=%zu unstuck=%d",
                  c.wall_follows, c.loops_closed, c.legs, c.legs_seen, c.legs_arrived,
                  c.legs_timed_out, c.legs_blocked, explorer_->blacklist().size(), c.unstucks);
    o << "explore: " << buf << "\n";
    std::snprintf(buf, sizeof(buf),
                  "wall_mm=%.0f total_mm=%.0f loop_closings=%d (failed %d) anchors=%zu",
                  c.wall_m * 1e3, c.total_m * 1e3, c.loop_closings, c.loop_closing_failures,
                  explorer_->anchors().size());
    o << "explore_travel: " << buf << "\n";
    for (const std::string& e : explorer_->events()) o << "explore_event: " << e << "\n";
    if (explorer_->events_not_kept())
      o << "explore_events_not_kept: " << explorer_->events_not_kept() << "\n";
  }
  if (mission_) {
    const task::Counters& c = mission_->counters();
    o << "mission_state: " << state_name_ << "\n";
    o << "rounds: " << c.rounds << "\n";
    o << "food_delivered: " << c.food_delivered << "\n";
    o << "food_known: " << c.food_known << "\n";
    o << "pickups: " << c.pickups << " (missed " << c.food_missed << ")\n";
    o << "replans: " << c.replans << " (off_path " << c.replans_off_path << ", low_confidence "
      << c.replans_low_confidence << ", unstuck " << c.replans_unstuck << ")\n";
    o << "relocalisations: " << c.relocalisations << " (failed " << c.relocalise_failures << ")\n";
    o << "relocalise_motions: evaluated " << c.relocalise_plans << ", split motions "
      << c.relocalise_split_motions << ", unsplittable " << c.relocalise_unsplittable << "\n";
    for (const RelocalisePlanRecord& r : plans_) {
      if (r.split) {
        std::snprintf(buf, sizeof(buf),
                      "t_s=%s modes=%d motion=turn_to_wall turn_deg=%.1f split=%.2f length_mm=%.0f",
                      TimeText(r.t_ms).c_str(), r.modes, r.turn_mdeg / 1000.0, r.split_q8 / 256.0,
                      r.length_um / 1000.0);
      } else {
        std::snprintf(buf, sizeof(buf), "t_s=%s modes=%d motion=none (unsplittable)",
                      TimeText(r.t_ms).c_str(), r.modes);
      }
      o << "relocalise_plan: " << buf << "\n";
    }
    if (plans_not_kept_) {
      o << "relocalise_plans_not_kept: " << plans_not_kept_ << " (beyond " << kMaxRelocalisePlans
        << ")\n";
    }
    o << "unstuck: " << c.unstuck << "\n";
    o << "mission_key_presses: " << c.key_presses << "\n";
    const int returns_on = c.returns_started - c.returns_completed - c.returns_abandoned;
    o << "returns: started " << c.returns_started << ", completed " << c.returns_completed
      << ", abandoned " << c.returns_abandoned << ", retried " << c.returns_retried << " (retries "
      << c.return_retries << "), in progress " << returns_on << "\n";
    for (const ReturnEventRecord& e : return_events_) {
      o << "return: t_s=" << TimeText(e.t_ms) << " n=" << e.number << " event=" << e.kind << "\n";
    }
    if (return_events_not_kept_) {
      o << "return_events_not_kept: " << return_events_not_kept_ << " (beyond " << kMaxReturnEvents
        << ")\n";
    }
    for (const DropOffRecord& d : drop_offs_) {
      std::snprintf(buf, sizeof(buf),
                    "t_s=%s round=%d food=%d est_x_m=%.4f est_y_m=%.4f est_nest_mm=%.1f",
                    TimeText(d.t_ms).c_str(), d.round, d.food, d.est_x_m, d.est_y_m,
                    d.est_nest_distance_m * 1e3);
      o << "drop_off: " << buf << "\n";
    }
  }
  return o.str();
}

}  // namespace khep::app
