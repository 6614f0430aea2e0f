#include "khep/app/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "khep/mapping/cell_map.hpp"
#include "khep/log/export.hpp"
#include "khep/mapping/ir_inverse_model.hpp"
#include "khep/robot.h"

namespace khep::app {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Stage 4 integrates the readings again only after this much motion: a
// robot standing still would otherwise drive every cell it sees to the
// clamp on one repeated reading.
constexpr double kMapMinMoveM = 0.005;
constexpr double kMapMinTurnRad = 5.0 * kPi / 180.0;
// The robot's body is free space: the disc under it is cleared (a little
// inside the 35 mm body radius, so a wall it touches is not cleared).
constexpr double kFootprintM = 0.030;

::khep_odom_params OdomParams(const Config& c) {
  ::khep_odom_params p;
  p.wheel_base_um = c.wheel_base_um;
  p.pulse_nm = c.pulse_nm;
  return p;
}

std::string PoseText(const PoseUm& p) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "x_mm=%.3f y_mm=%.3f heading_deg=%.3f",
                p.x_um / 1000.0, p.y_um / 1000.0, p.heading * (360.0 / 65536.0));
  return buf;
}

double RadFromA32(uint32_t a) {
  return static_cast<double>(static_cast<int32_t>(a)) * (kPi / 2147483648.0);
}

uint32_t A32FromRad(double rad) {
  double turns = rad / (2.0 * kPi);
  turns -= std::floor(turns);
  return static_cast<uint32_t>(static_cast<uint64_t>(std::llround(turns * 4294967296.0)) &
                               0xffffffffull);
}

uint16_t A16FromRad(double rad) { return static_cast<uint16_t>(A32FromRad(rad) >> 16); }

int32_t UmFromM(double m) {
  double um = std::round(m * 1e6);
  um = std::clamp(um, -2.0e9, 2.0e9);
  return static_cast<int32_t>(um);
}

double Wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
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

task::MissionConfig MissionConfigFor(const Config& c, const WorldInfo& w) {
  task::MissionConfig m;
  m.drive.mm_per_pulse = c.pulse_nm * 1e-6;
  m.drive.wheel_base_m = c.wheel_base_um * 1e-6;
  m.nest.centre = {w.nest_x_m, w.nest_y_m};
  m.nest.radius_m = w.nest_radius_m;
  return m;
}

}  // namespace

Pipeline::Pipeline(const Config& config, const WorldInfo& world)
    : config_(config), world_(world), dr_(OdomParams(config)) {
  const NavMode mode = config_.nav_mode;
  const bool wants_known_map = mode == NavMode::kLocalise || mode == NavMode::kMapOnly;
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
  if (wants_known_map) {
    try {
      loc_ = std::make_unique<localisation::Localiser>(mapping::ToCellMap(world_.map), loc_config_);
    } catch (const std::exception& e) {
      throw ConfigError(world_.map_path + ": the localiser cannot use this map: " + e.what());
    }
    if (config_.start == StartKind::kKnown) {
      loc_->StartAt({UmFromM(world_.start_x_m), UmFromM(world_.start_y_m),
                     A32FromRad(world_.start_theta_rad)});
    } else {
      loc_->StartGlobal();
    }
  }
  grid_ = std::make_unique<mapping::OccupancyGrid>(config_.map_resolution_mm * 1000);
  next_rebuild_ms_ = static_cast<uint64_t>(config_.baseline_map_period_s) * 1000u;
  if (config_.drive_mode == DriveMode::kMission) {
    mission_ = std::make_unique<task::Mission>(MissionConfigFor(config_, world_), world_.map);
  }
  est_.x_m = world_.start_x_m;
  est_.y_m = world_.start_y_m;
  est_.theta_rad = world_.start_theta_rad;
  est_.confident = !loc_;
  if (loc_) {
    const localisation::Estimate& e = loc_->estimate();
    est_.particles = e.particles;
    est_.confident = e.confident;
    est_.from_filter = true;
  }
}

Pipeline::~Pipeline() = default;

void Pipeline::Digest(const link::Message& m) {
  uint8_t buf[KHEP_MAX_PAYLOAD + 9];
  buf[0] = link::IdOf(m);
  for (int i = 0; i < 8; i++) {
    buf[1 + i] = static_cast<uint8_t>(mission_t_ms_ >> (8 * i));
  }
  size_t n = 9 + link::PackPayload(m, buf + 9);
  for (size_t i = 0; i < n; i++) {
    digest_ = (digest_ ^ buf[i]) * 1099511628211ull;  // FNV-1a 64
  }
}

double Pipeline::telemetry_rate_hz() const {
  if (recent_.size() < 2) return 0.0;
  uint64_t span = recent_.back() - recent_.front();
  return span ? 1000.0 * static_cast<double>(recent_.size() - 1) /
                    static_cast<double>(span)
              : 0.0;
}

void Pipeline::MapFramePose(const PoseUm& odo, double* x_m, double* y_m,
                            double* theta_rad) const {
  const double c = std::cos(world_.start_theta_rad), s = std::sin(world_.start_theta_rad);
  const double x = odo.x_um * 1e-6, y = odo.y_um * 1e-6;
  *x_m = world_.start_x_m + c * x - s * y;
  *y_m = world_.start_y_m + s * x + c * y;
  *theta_rad = Wrap(world_.start_theta_rad + RadFromA32(static_cast<uint32_t>(odo.heading) << 16));
}

void Pipeline::OnEvent(const link::LinkEvent& e, std::vector<link::Message>* out) {
  if (const auto* up = std::get_if<link::SessionUp>(&e)) {
    session_up_ = true;
    protocol_ = up->protocol;
    sessions_++;
    if (up->protocol == link::Protocol::kBinary && up->info.period_ms) {
      period_ms_ = up->info.period_ms;
    }
    if (up->protocol == link::Protocol::kStock) {
      fw_pose_valid_ = false;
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
    ambient_frames_++;
    ambient_ = *a;
    have_ambient_ = true;
  } else if (const auto* f = std::get_if<::khep_fault>(&rx.message)) {
    faults_++;
    if (f->code == KHEP_FAULT_WATCHDOG) watchdog_faults_++;
  }
}

void Pipeline::OnTelemetry(const ::khep_telemetry& t, bool stock,
                           std::vector<link::Message>* out) {
  // 1. Mission time: robot time until the robot restarts.
  const uint64_t before_ms = mission_t_ms_;
  if (!have_time_) {
    offset_ms_ = 0;
  } else if (t.t_ms < last_robot_t_ms_) {
    // The robot restarted: its clock and counters began again at 0.
    restarts_++;
    offset_ms_ = static_cast<int64_t>(mission_t_ms_) + period_ms_ -
                 static_cast<int64_t>(t.t_ms);
    dr_.Rebase();
  }
  last_robot_t_ms_ = t.t_ms;
  int64_t m = static_cast<int64_t>(t.t_ms) + offset_ms_;
  mission_t_ms_ = m > 0 ? static_cast<uint64_t>(m) : 0;
  dt_ms_ = have_time_ ? static_cast<uint32_t>(std::min<uint64_t>(mission_t_ms_ - before_ms, 60000))
                      : period_ms_;
  have_time_ = true;
  telemetry_++;
  recent_.push_back(mission_t_ms_);
  while (recent_.size() > 1 && recent_.back() - recent_.front() > 1000) {
    recent_.pop_front();
  }

  // 2. Dead reckoning beside the firmware's pose.
  dr_.Update(t.left_pulses, t.right_pulses);
  if (!stock) {
    fw_pose_.x_um = t.x_um;
    fw_pose_.y_um = t.y_um;
    fw_pose_.heading = t.heading;
    fw_pose_valid_ = true;
  }
  if (host_tum_) {
    double x, y, th;
    MapFramePose(dr_.pose(), &x, &y, &th);
    log::WriteTumLine(*host_tum_, mission_t_ms_, UmFromM(x), UmFromM(y), A16FromRad(th));
  }
  if (firmware_tum_ && !stock) {
    log::WriteTumLine(*firmware_tum_, mission_t_ms_, t.x_um, t.y_um, t.heading);
  }

  // IR health on the odometry, then the readings the behaviours see: a
  // flagged sensor reads its current floor, i.e. nothing (see the header).
  uint16_t raw_ir[8];
  for (int i = 0; i < 8; i++) raw_ir[i] = t.ir[i];
  {
    const PoseUm h = dr_.pose();
    health_.Update(mission_t_ms_, h.x_um, h.y_um, dr_.heading_a32(), raw_ir, WallExpectedMask());
  }
  const uint8_t ignored = health_.ignored_mask();
  for (int i = 0; i < 8; i++) {
    ir_used_[i] = (ignored >> i) & 1u
                      ? static_cast<uint16_t>(std::max(0.0, std::floor(ir_baseline_.baseline(i))))
                      : raw_ir[i];
  }

  // The IR readings on the response curve's floor (see the header).
  control::IrReadings ir{};
  for (int i = 0; i < 8; i++) ir[i] = ir_used_[i];
  ir_baseline_.Update(ir, dt_ms_);
  const control::IrSignals sig = ir_baseline_.Signals(ir);
  const int curve_floor = ir_curve_.points().back().raw;
  for (int i = 0; i < 8; i++) {
    ir_ref_[i] = static_cast<uint16_t>(std::clamp(sig[i] + curve_floor, 0, 1023));
  }

  // 3. Localisation, 4. mapping.
  Localise(t);
  if (estimate_tum_) {
    log::WriteTumLine(*estimate_tum_, mission_t_ms_, UmFromM(est_.x_m), UmFromM(est_.y_m),
                      A16FromRad(est_.theta_rad));
  }
  if (estimate_csv_) {
    char buf[192];
    std::snprintf(buf, sizeof(buf), "%s,%.6f,%.6f,%.6f,%.6f,%.6f,%u,%d\n",
                  TimeText(mission_t_ms_).c_str(), est_.x_m, est_.y_m, est_.theta_rad,
                  est_.sd_xy_m, est_.sd_theta_rad, est_.particles, est_.confident ? 1 : 0);
    *estimate_csv_ << buf;
  }
  Map(t);

  // 5., 6. Behaviour and command.
  Decide(t, out);
  have_ambient_ = false;
}

// Bit k: the map, at the confident estimate in use, has a wall within
// kWallExpectedUm in front of sensor k (the IR health monitor's evidence
// that a sensor reading nothing should see something: a wall at 40 mm
// reflects about 110 counts, 55 at the sheet's lowest gain, far above the
// floor noise). 0 without a filter.
uint8_t Pipeline::WallExpectedMask() const {
  if (!loc_ || !est_.from_filter || !est_.confident) return 0;
  constexpr int32_t kWallExpectedUm = 40000;
  const double c = std::cos(est_.theta_rad), s = std::sin(est_.theta_rad);
  const uint32_t th_a32 = A32FromRad(est_.theta_rad);
  const std::vector<localisation::IrSensorPose>& mounts = loc_config_.ir.sensors;
  uint8_t mask = 0;
  for (size_t k = 0; k < mounts.size() && k < 8; k++) {
    const double mx = mounts[k].x_um * 1e-6, my = mounts[k].y_um * 1e-6;
    const int32_t r = loc_->beam_map().Range(UmFromM(est_.x_m + c * mx - s * my),
                                             UmFromM(est_.y_m + s * mx + c * my),
                                             th_a32 + mounts[k].heading);
    if (r != localisation::BeamMap::kNoHit && r <= kWallExpectedUm) {
      mask = static_cast<uint8_t>(mask | (1u << k));
    }
  }
  return mask;
}

void Pipeline::Localise(const ::khep_telemetry& t) {
  const PoseUm h = dr_.pose();
  const localisation::Pose odom{h.x_um, h.y_um, dr_.heading_a32()};
  if (config_.nav_mode == NavMode::kBaseline2016 && mission_t_ms_ >= next_rebuild_ms_) {
    next_rebuild_ms_ = mission_t_ms_ + static_cast<uint64_t>(config_.baseline_map_period_s) * 1000u;
    RebuildBaselineLocaliser();
  }
  if (!loc_) {
    // Dead reckoning from the start pose.
    MapFramePose(h, &est_.x_m, &est_.y_m, &est_.theta_rad);
    est_.sd_xy_m = est_.sd_theta_rad = 0;
    est_.particles = 0;
    est_.confident = true;
    est_.from_filter = false;
    return;
  }
  // Raw readings: the localiser tracks each sensor's floor itself, against
  // the map (IrFloorParams), better than a lower envelope can.
  uint16_t raw[8];
  for (int i = 0; i < 8; i++) raw[i] = t.ir[i];
  loc_->SetIgnoredSensors(health_.ignored_mask());
  const bool ran = loc_->Update(static_cast<uint32_t>(mission_t_ms_), odom, raw, 8);
  if (ran || !loc_have_odom_) {
    loc_odom_ = odom;
    loc_have_odom_ = true;
  }
  // The estimate is as of its last update: move it on by the odometry
  // since then, in the robot frame of that update.
  const localisation::Estimate& e = loc_->estimate();
  const double dx = (static_cast<int64_t>(odom.x_um) - loc_odom_.x_um) * 1e-6;
  const double dy = (static_cast<int64_t>(odom.y_um) - loc_odom_.y_um) * 1e-6;
  const double th0 = RadFromA32(loc_odom_.theta);
  const double lx = std::cos(th0) * dx + std::sin(th0) * dy;
  const double ly = -std::sin(th0) * dx + std::cos(th0) * dy;
  const double dth = RadFromA32(odom.theta - loc_odom_.theta);
  const double eth = RadFromA32(e.mean.theta);
  est_.x_m = e.mean.x_um * 1e-6 + std::cos(eth) * lx - std::sin(eth) * ly;
  est_.y_m = e.mean.y_um * 1e-6 + std::sin(eth) * lx + std::cos(eth) * ly;
  est_.theta_rad = Wrap(eth + dth);
  est_.sd_xy_m = std::sqrt(static_cast<double>(std::max<int64_t>(0, e.cov_xx_um2 + e.cov_yy_um2))) * 1e-6;
  est_.sd_theta_rad = std::sqrt(static_cast<double>(std::max<int64_t>(0, e.var_theta_urad2))) * 1e-6;
  est_.particles = e.particles;
  est_.confident = e.confident;
  est_.from_filter = true;
}

void Pipeline::RebuildBaselineLocaliser() {
  // The 2016 system: AMCL given the map its own mapper built from AMCL's
  // poses. A new map restarts the filter around the current estimate.
  mapping::OccupancyGrid::ImageOptions opt;
  const mapping::MapImage img = grid_->ToMapImage(opt);
  if (img.width == 0 || img.height == 0) return;
  std::unique_ptr<localisation::Localiser> fresh;
  try {
    fresh = std::make_unique<localisation::Localiser>(mapping::ToCellMap(img), loc_config_);
  } catch (const std::exception&) {
    return;  // no free space yet: keep what there is
  }
  fresh->StartAt({UmFromM(est_.x_m), UmFromM(est_.y_m), A32FromRad(est_.theta_rad)});
  if (loc_) loc_updates_before_ += loc_->updates();
  loc_ = std::move(fresh);
  loc_have_odom_ = false;
  loc_rebuilds_++;
}

void Pipeline::Map(const ::khep_telemetry& t) {
  (void)t;
  double x = est_.x_m, y = est_.y_m, th = est_.theta_rad;
  switch (config_.nav_mode) {
    case NavMode::kMapOnly: {
      TruePose p;
      if (!truth_ || !truth_->At(static_cast<double>(mission_t_ms_) / 1000.0, &p)) return;
      x = p.x_m;
      y = p.y_m;
      th = p.theta_rad;
      break;
    }
    case NavMode::kLocalise:
      if (!est_.confident) return;  // a map from a pose the filter doubts is worse than none
      break;
    case NavMode::kDeadReckoning:
    case NavMode::kBaseline2016:
      break;
  }
  if (mapped_once_ && std::hypot(x - map_last_x_m_, y - map_last_y_m_) < kMapMinMoveM &&
      std::fabs(Wrap(th - map_last_theta_rad_)) < kMapMinTurnRad) {
    return;
  }
  mapped_once_ = true;
  map_last_x_m_ = x;
  map_last_y_m_ = y;
  map_last_theta_rad_ = th;
  map_updates_++;

  // The footprint first, so the readings' hits win where they overlap.
  const int32_t res_um = grid_->resolution_um();
  const int32_t r_cells = static_cast<int32_t>(kFootprintM * 1e6 / res_um);
  const mapping::CellIndex c0 = grid_->CellAt(UmFromM(x), UmFromM(y));
  for (int32_t dy = -r_cells; dy <= r_cells; dy++) {
    for (int32_t dx = -r_cells; dx <= r_cells; dx++) {
      if (dx * dx + dy * dy > r_cells * r_cells) continue;
      grid_->ApplyMiss({c0.x + dx, c0.y + dy});
    }
  }
  const double c = std::cos(th), s = std::sin(th);
  const uint32_t th_a32 = A32FromRad(th);
  mapping::IrInverseParams params;
  const int32_t raw_at_max = ir_curve_.RawAt(params.max_range_um);
  const std::vector<localisation::IrSensorPose>& mounts = loc_config_.ir.sensors;
  for (size_t k = 0; k < mounts.size() && k < 8; k++) {
    if ((health_.ignored_mask() >> k) & 1u) continue;  // a flagged sensor maps nothing
    const double mx = mounts[k].x_um * 1e-6, my = mounts[k].y_um * 1e-6;
    mapping::SensorPoseUm sp;
    sp.x_um = UmFromM(x + c * mx - s * my);
    sp.y_um = UmFromM(y + s * mx + c * my);
    sp.heading = th_a32 + mounts[k].heading;
    const int32_t raw = ir_ref_[k];
    const int32_t d_um = raw >= raw_at_max ? ir_curve_.DistanceAt(raw) : -1;
    mapping::IntegrateIrReading(grid_.get(), sp, d_um, params);
  }
}

void Pipeline::Send(int left, int right, bool every_step, std::vector<link::Message>* out) {
  left = std::clamp(left, -127, 127);
  right = std::clamp(right, -127, 127);
  bool changed = !have_cmd_ || left != cmd_left_ || right != cmd_right_;
  bool due = every_step || !have_cmd_ ||
             mission_t_ms_ - cmd_t_ms_ >= static_cast<uint64_t>(config_.command_period_ms);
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
  cmd_t_ms_ = mission_t_ms_;
}

void Pipeline::OnKeyPress() {
  key_presses_++;
  if (mission_) keys_pending_++;
}

void Pipeline::Decide(const ::khep_telemetry& t, std::vector<link::Message>* out) {
  if (mission_) {
    task::Inputs in;
    in.t_ms = static_cast<uint32_t>(mission_t_ms_);
    in.left_pulses = t.left_pulses;
    in.right_pulses = t.right_pulses;
    for (int i = 0; i < 8; i++) in.ir[i] = ir_used_[i];
    in.has_ambient = have_ambient_;
    for (int i = 0; i < 8; i++) in.ambient[i] = ambient_.ambient[i];
    in.estimate.pose = {est_.x_m, est_.y_m, est_.theta_rad};
    in.estimate.covariance[0] = in.estimate.covariance[4] = est_.sd_xy_m * est_.sd_xy_m / 2;
    in.estimate.covariance[8] = est_.sd_theta_rad * est_.sd_theta_rad;
    in.estimate.confident = est_.confident;
    if (keys_pending_) {
      in.key_press = true;
      keys_pending_--;
    }
    const task::Outputs o = mission_->Step(in);
    state_name_ = o.state_name;
    if (o.drop_off) {
      DropOffRecord r;
      r.t_ms = mission_t_ms_;
      r.est_x_m = o.drop_off->pose.x_m;
      r.est_y_m = o.drop_off->pose.y_m;
      r.est_nest_distance_m = o.drop_off->nest_distance_m;
      r.food = o.drop_off->food;
      r.round = o.drop_off->round;
      drop_offs_.push_back(r);
    }
    const bool following = o.follow == control::FollowMode::kTrack ||
                           o.follow == control::FollowMode::kFinal;
    if (following) {
      if (following_now_ && !following_.empty()) {
        following_.back().second = mission_t_ms_ + period_ms_;
      } else {
        following_.emplace_back(mission_t_ms_, mission_t_ms_ + period_ms_);
      }
    }
    following_now_ = following;
    // Every step: the mission's limiter ramps the command each step, and
    // the simulator's fast mode waits for an answer to every TELEMETRY.
    Send(o.wheels.left, o.wheels.right, true, out);
    return;
  }
  int left = 0;
  int right = 0;
  if (config_.drive_mode == DriveMode::kWander) {
    // Braitenberg-style avoidance on the proximity sensors (0 left side ..
    // 5 right side, hardware sheet 1), with a spin that persists until the
    // front is clear so corners do not cause dithering.
    const int thr = config_.ir_threshold;
    const uint16_t* ir = ir_used_;
    const int l = std::max({ir[0], ir[1], ir[2]});
    const int r = std::max({ir[3], ir[4], ir[5]});
    const int front = std::max(ir[2], ir[3]);
    if (front > thr || (spin_ != 0 && std::max({ir[1], ir[2], ir[3], ir[4]}) > thr / 2)) {
      if (spin_ == 0) spin_ = l >= r ? 1 : -1;
      left = spin_ * config_.turn;
      right = -spin_ * config_.turn;
    } else {
      spin_ = 0;
      left = right = config_.cruise;
      if (l > thr && l >= r) {
        left += config_.turn;
        right -= config_.turn;
      } else if (r > thr) {
        left -= config_.turn;
        right += config_.turn;
      }
    }
  }
  Send(left, right, false, out);
}

std::string Pipeline::Summary() const {
  std::ostringstream o;
  char buf[160];
  o << "telemetry: " << telemetry_ << "\n";
  o << "ambient: " << ambient_frames_ << "\n";
  o << "mission_time_ms: " << mission_t_ms_ << "\n";
  o << "sessions: " << sessions_ << "\n";
  o << "session_downs: " << downs_ << "\n";
  o << "robot_restarts: " << restarts_ << "\n";
  o << "odometry_jumps: " << dr_.jumps() << "\n";
  o << "faults: " << faults_ << " (watchdog " << watchdog_faults_ << ")\n";
  o << "commands: " << commands_ << "\n";
  std::snprintf(buf, sizeof(buf), "0x%016llx", static_cast<unsigned long long>(digest_));
  o << "command_digest: " << buf << "\n";
  o << "key_presses: " << key_presses_ << "\n";
  o << "robot_constants: wheel_base_um=" << config_.wheel_base_um
    << " pulse_nm=" << config_.pulse_nm << "\n";
  o << "mode: " << NavModeName(config_.nav_mode) << "\n";
  o << "start: " << StartKindName(config_.start) << "\n";
  o << "task: " << DriveModeName(config_.drive_mode) << "\n";
  o << "world: " << (world_.path.empty() ? std::string("none") : world_.name) << "\n";
  PoseUm h = dr_.pose();
  o << "host_pose: " << PoseText(h) << "\n";
  if (fw_pose_valid_) {
    o << "firmware_pose: " << PoseText(fw_pose_) << "\n";
    double dx = (h.x_um - static_cast<double>(fw_pose_.x_um)) / 1000.0;
    double dy = (h.y_um - static_cast<double>(fw_pose_.y_um)) / 1000.0;
    std::snprintf(buf, sizeof(buf), "%.3f", std::sqrt(dx * dx + dy * dy));
    o << "host_minus_firmware_mm: " << buf << "\n";
  } else {
    o << "firmware_pose: none (stock protocol)\n";
  }
  std::snprintf(buf, sizeof(buf), "x_m=%.4f y_m=%.4f theta_deg=%.2f sd_xy_mm=%.1f sd_theta_deg=%.2f",
                est_.x_m, est_.y_m, est_.theta_rad * 180.0 / kPi, est_.sd_xy_m * 1e3,
                est_.sd_theta_rad * 180.0 / kPi);
  o << "estimate: " << buf << " particles=" << est_.particles
    << " confident=" << (est_.confident ? "yes" : "no") << "\n";
  o << "localiser_updates: " << localiser_updates() << "\n";
  if (loc_ && loc_config_.odom_calibration.enabled) {
    // The online odometry calibration's fit (localisation/odom_calibration.hpp).
    const localisation::OdomCalibration& c = loc_->odom_calibration();
    std::snprintf(buf, sizeof(buf),
                  "turn_scale=%.4f drift_deg_per_m=%.2f equations=%u rejected=%u",
                  c.rot_q16() / 65536.0, c.drift_urad_per_m() * 1e-6 * 180.0 / kPi, c.equations(),
                  c.rejected());
    o << "odom_calibration: " << buf << "\n";
  }
  if (config_.nav_mode == NavMode::kBaseline2016) {
    o << "localiser_rebuilds: " << loc_rebuilds_ << "\n";
  }
  o << "map_updates: " << map_updates_ << "\n";
  {
    // IR health: per sensor stuck/dead flags, recoveries, time flagged.
    uint32_t stuck = 0, dead = 0, rec = 0;
    std::string per;
    for (int k = 0; k < kIrSensors; k++) {
      stuck += health_.stuck_flags(k);
      dead += health_.dead_flags(k);
      rec += health_.recoveries(k);
      if (health_.stuck_flags(k) + health_.dead_flags(k) == 0) continue;
      std::snprintf(buf, sizeof(buf), " %d:stuck=%u,dead=%u,recovered=%u,flagged_s=%s,now=%s", k,
                    health_.stuck_flags(k), health_.dead_flags(k), health_.recoveries(k),
                    TimeText(health_.flagged_ms(k)).c_str(), IrFaultName(health_.fault(k)));
      per += buf;
    }
    o << "ir_health: stuck " << stuck << ", dead " << dead << ", recovered " << rec
      << ", ignored_now 0x" << std::hex << static_cast<unsigned>(health_.ignored_mask())
      << std::dec << per << "\n";
    for (const IrHealthEvent& e : health_.events()) o << "ir_health_event: " << IrHealthEventText(e) << "\n";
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
    o << "unstuck: " << c.unstuck << "\n";
    o << "mission_key_presses: " << c.key_presses << "\n";
    for (const DropOffRecord& d : drop_offs_) {
      std::snprintf(buf, sizeof(buf), "t_s=%s round=%d food=%d est_x_m=%.4f est_y_m=%.4f est_nest_mm=%.1f",
                    TimeText(d.t_ms).c_str(), d.round, d.food, d.est_x_m, d.est_y_m,
                    d.est_nest_distance_m * 1e3);
      o << "drop_off: " << buf << "\n";
    }
  }
  return o.str();
}

}  // namespace khep::app
