#include "loc_trial.hpp"

#include <khep/odom.h>
#include <khep/robot.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "khep/mapping/cell_map.hpp"
#include "khep/pose.hpp"
#include "khep/sim/grid.hpp"
#include "khep/sim/rng.hpp"
#include "khep/sim/robot.hpp"

namespace khep::localisation::trial {

namespace {

using khep::kIrCount;
using khep::kPi;
using khep::kTwoPi;
constexpr uint64_t kStreamDriver = 101, kStreamKidnap = 102;

// The seeded wall-following driver (see loc_trial.hpp).
class Driver {
 public:
  Driver(const sim::Grid& grid, const TrialConfig& cfg, uint64_t seed)
      : grid_(grid), cfg_(cfg), rng_(seed) {
    side_ = rng_.Uniform() < 0.5 ? 1 : -1;
    state_ = State::kCross;
    until_s_ = 0;
  }

  // Wheel commands (speed units, pulses per 10 ms) for the next frame.
  void Command(const khep::Pose2& p, double t_s, int16_t* left, int16_t* right) {
    const double body = KHEP_BODY_RADIUS_UM * 1e-6;
    const double front = MinCast(p, 0, 0.6, 5);
    double v = 0, w = 0;  // m/s, rad/s
    switch (state_) {
      case State::kFollow: {
        const double gap_now = MinCast(p, side_ * kPi / 2, 0.9, 5) - body;
        if (t_s >= until_s_ && gap_now < 0.06) {  // spin beside the wall, not in the open
          state_ = State::kSpin;
          spin_left_rad_ = (kPi / 2 + rng_.Uniform() * 2.5 * kPi) * (rng_.Uniform() < 0.5 ? 1 : -1);
          break;
        }
        if (front < body + 0.045) {  // wall ahead: turn away from the followed side
          w = -side_ * 1.0;
          break;
        }
        const double gap = gap_now;
        v = cfg_.speed_m_s;
        if (gap > 0.12) {
          // Lost the wall (an outside corner): arc towards it, and after
          // 2.5 s (about 130 deg) without finding it cross to the next wall.
          if (lost_since_s_ < 0) lost_since_s_ = t_s;
          if (t_s - lost_since_s_ > 2.5) {
            state_ = State::kCross;
            lost_since_s_ = -1;
            break;
          }
          w = side_ * 0.9;
        } else {
          lost_since_s_ = -1;
          w = std::clamp(side_ * 12.0 * (gap - cfg_.wall_gap_m), -1.2, 1.2);
        }
        break;
      }
      case State::kSpin: {
        const double step =
            std::copysign(std::min(0.9, std::fabs(spin_left_rad_) / 0.02), spin_left_rad_);
        w = step;
        spin_left_rad_ -= step * 0.02;
        if (std::fabs(spin_left_rad_) < 1e-3) state_ = State::kCross;
        break;
      }
      case State::kCross: {
        if (front < body + 0.05) {
          state_ = State::kFollow;
          side_ = rng_.Uniform() < 0.5 ? 1 : -1;
          until_s_ = t_s + 15 + 25 * rng_.Uniform();
          w = -side_ * 1.0;
          break;
        }
        v = cfg_.speed_m_s;
        break;
      }
    }
    // Differential drive: wheel speeds in units of 8 mm/s (1 pulse / 10 ms).
    const double unit = KHEP_PULSE_NM * 1e-9 / 0.01;
    const double half_base = KHEP_WHEEL_BASE_UM * 1e-6 / 2;
    *left = static_cast<int16_t>(std::lround((v - w * half_base) / unit));
    *right = static_cast<int16_t>(std::lround((v + w * half_base) / unit));
  }

 private:
  enum class State { kFollow, kSpin, kCross };

  // Shortest ray from the centre over a fan of n rays around `dir` (robot
  // frame), half-width `half` rad.
  double MinCast(const khep::Pose2& p, double dir, double half, int n) const {
    double best = 1.0;
    for (int k = 0; k < n; k++) {
      const double a = dir - half + 2 * half * k / (n - 1);
      best = std::min(best, grid_.Cast(p.x_m, p.y_m, p.theta_rad + a, 1.0));
    }
    return best;
  }

  const sim::Grid& grid_;
  const TrialConfig& cfg_;
  sim::Rng rng_;
  State state_;
  int side_;
  double until_s_;
  double spin_left_rad_ = 0;
  double lost_since_s_ = -1;
};

khep::Pose2 RandomFreePose(const sim::Grid& grid, sim::Rng* rng, const khep::Pose2& away_from) {
  const double w = grid.width() * grid.resolution_m(), h = grid.height() * grid.resolution_m();
  for (int tries = 0; tries < 100000; tries++) {
    khep::Pose2 p{rng->Uniform() * w, rng->Uniform() * h, rng->Uniform(-kPi, kPi)};
    // Inside the arena (the driver casts rays from it) and 6 cm off walls.
    if (grid.BlockedAt(p.x_m, p.y_m) || grid.DiscContact(p.x_m, p.y_m, 0.06).penetration_m > 0)
      continue;
    if (std::hypot(p.x_m - away_from.x_m, p.y_m - away_from.y_m) < 0.3) continue;
    bool enclosed = true;  // every direction meets a wall within 3 m
    for (int k = 0; k < 8 && enclosed; k++)
      enclosed = grid.Cast(p.x_m, p.y_m, k * kPi / 4, 3.0) < 3.0;
    if (enclosed) return p;
  }
  throw std::runtime_error("loc_trial: no free pose for the kidnap");
}

// The first time from which `ok` holds for hold_s (or to the end, if at
// least hold_s remains); -1 if none.
double ConvergedAt(const std::vector<double>& t, const std::vector<bool>& ok, double from_s,
                   double hold_s) {
  const double end = t.empty() ? 0 : t.back();
  for (size_t i = 0; i < t.size(); i++) {
    if (t[i] < from_s || !ok[i]) continue;
    if (end - t[i] < hold_s) return -1;
    size_t j = i;
    while (j < t.size() && ok[j] && t[j] - t[i] < hold_s) j++;
    if (j == t.size() || t[j] - t[i] >= hold_s) return t[i] - from_s;
    i = j;
  }
  return -1;
}

}  // namespace

std::vector<IrSensorPose> SensorPoses(const sim::World& world) {
  std::vector<IrSensorPose> v;
  for (const khep::Pose2& p : world.ir.poses)
    v.push_back({khep::UmFromM(p.x_m), khep::UmFromM(p.y_m), khep::Angle32FromRad(p.theta_rad)});
  return v;
}

TrialResult RunTrial(const sim::World& world, const TrialConfig& cfg) {
  TrialResult res;
  sim::SimRobot robot(world, cfg.seed);
  Localiser loc(mapping::ToCellMap(world.map), cfg.loc);
  Driver driver(robot.grid(), cfg, sim::StreamSeed(cfg.seed, kStreamDriver));
  sim::Rng kidnap_rng(sim::StreamSeed(cfg.seed, kStreamKidnap));

  khep_odom_params op{KHEP_WHEEL_BASE_UM, KHEP_PULSE_NM};
  khep_odom odom;
  khep_odom_init(&odom, &op, robot.left_pulses(), robot.right_pulses());
  const khep::Pose2 start = robot.pose();
  if (cfg.kind == Kind::kGlobal)
    loc.StartGlobal();
  else
    loc.StartAt(khep::FxFromPose(start));

  std::vector<double> ts;
  std::vector<bool> ok;
  std::vector<double> err_pos, err_th;
  double from_s = 0;  // scoring of convergence starts here
  bool kidnapped = false;
  double us_sum = 0;
  double dr_se = 0, dr_sh = 0;
  int dr_n = 0;
  khep::Pose2 last = robot.pose();
  const int frames = static_cast<int>(std::lround(cfg.duration_s / 0.02));
  for (int f = 0; f <= frames; f++) {
    const uint32_t t_ms = static_cast<uint32_t>(f) * 20u;
    const double t_s = t_ms / 1000.0;
    if (cfg.kind == Kind::kKidnap && !kidnapped && t_s >= cfg.kidnap_at_s) {
      robot.Teleport(RandomFreePose(robot.grid(), &kidnap_rng, robot.pose()));
      kidnapped = true;
      from_s = t_s;
      last = robot.pose();
    }
    robot.RefreshSensors();
    if (khep_odom_update(&odom, robot.left_pulses(), robot.right_pulses()) != 0) {
      // A jump the integrator refused cannot happen at 20 ms frames.
      throw std::runtime_error("loc_trial: odometry step refused");
    }
    int32_t ox = 0, oy = 0;
    angle16_t oh = 0;
    khep_odom_pose(&odom, &ox, &oy, &oh);
    const Pose odom_pose{ox, oy, static_cast<uint32_t>(oh) << 16};
    uint16_t ir[kIrCount];
    for (int k = 0; k < kIrCount; k++) ir[k] = robot.ir()[static_cast<size_t>(k)];

    const auto c0 = std::chrono::steady_clock::now();
    const bool ran = loc.Update(t_ms, odom_pose, ir, 8);
    const auto c1 = std::chrono::steady_clock::now();
    if (ran) {
      res.updates++;
      us_sum += std::chrono::duration<double, std::micro>(c1 - c0).count();
    }
    const Estimate& e = loc.estimate();
    res.max_particles = std::max(res.max_particles, e.particles);
    const khep::Pose2& p = robot.pose();
    res.distance_m += std::hypot(p.x_m - last.x_m, p.y_m - last.y_m);
    last = p;
    const double ep = std::hypot(e.mean.x_um * 1e-6 - p.x_m, e.mean.y_um * 1e-6 - p.y_m);
    const double eh = std::fabs(khep::WrapAngle(khep::RadFromAngle32(e.mean.theta) - p.theta_rad));
    ts.push_back(t_s);
    ok.push_back(ep <= cfg.converge_pos_m && eh <= cfg.converge_theta_rad);
    err_pos.push_back(ep);
    err_th.push_back(eh);
    res.frames++;
    if (e.confident) {
      res.confident_frames++;
      if (ep > 0.05 || eh > 10 * kPi / 180) {
        res.confident_wrong_frames++;
        res.worst_confident_err_m = std::max(res.worst_confident_err_m, ep);
      }
      if (res.first_confident_s < 0 && t_s >= from_s && (cfg.kind != Kind::kKidnap || kidnapped))
        res.first_confident_s = t_s - from_s;
    }
    if (cfg.kind == Kind::kKnown) {
      // Dead reckoning: the odometry pose placed at the true start.
      const double c = std::cos(start.theta_rad), s = std::sin(start.theta_rad);
      const double dx = start.x_m + c * ox * 1e-6 - s * oy * 1e-6;
      const double dy = start.y_m + s * ox * 1e-6 + c * oy * 1e-6;
      const double dth = start.theta_rad + oh * (kTwoPi / 65536.0);
      const double de = std::hypot(dx - p.x_m, dy - p.y_m);
      dr_se += de * de;
      dr_sh += khep::WrapAngle(dth - p.theta_rad) * khep::WrapAngle(dth - p.theta_rad);
      dr_n++;
      res.dr_final_pos_m = de;
    }
    if (cfg.trace) {
      std::fprintf(cfg.trace, "%.2f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%u,%u,%u,%.1f", t_s, p.x_m,
                   p.y_m, p.theta_rad, e.mean.x_um * 1e-6, e.mean.y_um * 1e-6,
                   khep::RadFromAngle32(e.mean.theta), e.confident ? 1 : 0, e.particles,
                   e.cluster_permille, e.injected, ep * 1000);
      for (int k = 0; k < kIrCount; k++) std::fprintf(cfg.trace, ",%u", ir[k]);
      std::fprintf(cfg.trace, ",%.3f,%.3f", loc.filter().w_slow_log2() / 65536.0,
                   loc.filter().w_fast_log2() / 65536.0);
      for (int k = 0; k < kIrCount; k++) std::fprintf(cfg.trace, ",%d", loc.ir_floor_q8(k) >> 8);
      std::fprintf(cfg.trace, "\n");
    }

    int16_t l = 0, r = 0;
    driver.Command(p, t_s, &l, &r);
    robot.SetWheelCommand(l, r);
    for (int k = 0; k < 20; k++) robot.Step(0.001);
  }
  res.mean_update_us = res.updates ? us_sum / res.updates : 0;
  res.recovery = loc.filter().recovery();
  if (cfg.kind != Kind::kKnown) res.converged_s = ConvergedAt(ts, ok, from_s, cfg.hold_s);
  // Error statistics over the scored frames.
  const double score_from =
      cfg.kind == Kind::kKnown ? 0 : (res.converged_s < 0 ? 1e300 : from_s + res.converged_s);
  double se = 0, sh = 0;
  int n = 0;
  for (size_t i = 0; i < ts.size(); i++) {
    if (ts[i] < score_from) continue;
    se += err_pos[i] * err_pos[i];
    sh += err_th[i] * err_th[i];
    res.max_pos_m = std::max(res.max_pos_m, err_pos[i]);
    n++;
  }
  res.rmse_pos_m = n ? std::sqrt(se / n) : 0;
  res.rmse_theta_rad = n ? std::sqrt(sh / n) : 0;
  res.dr_rmse_pos_m = dr_n ? std::sqrt(dr_se / dr_n) : 0;
  res.dr_rmse_theta_rad = dr_n ? std::sqrt(dr_sh / dr_n) : 0;
  const int n_ir = std::min<int>(static_cast<int>(cfg.loc.ir.sensors.size()), khep::kIrCount);
  double ge = 0, gn = 0;
  for (int j = 0; j < n_ir; j++) {
    const double truth = robot.drawn().ir_gain[static_cast<size_t>(j)];
    const double est = loc.ir_gain_q16(j) / 65536.0;
    ge += (est - truth) * (est - truth) / (truth * truth);
    gn += (1 - truth) * (1 - truth) / (truth * truth);
  }
  res.gain_rms_err = n_ir ? std::sqrt(ge / n_ir) : 0;
  res.gain_rms_err_nominal = n_ir ? std::sqrt(gn / n_ir) : 0;
  return res;
}

}  // namespace khep::localisation::trial
