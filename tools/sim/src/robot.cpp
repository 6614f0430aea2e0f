#include "khep/sim/robot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "khep/pose.hpp"
#include "khep/sim/ir_model.hpp"

namespace khep::sim {
namespace {

// Overlap the robot may have with a wall before a move counts as blocked.
// Keeps sliding along rasterised (staircase) walls possible without letting
// the robot sink in.
constexpr double kSlopM = 0.0005;
// A contact is one collision event until the robot has been free this long.
constexpr double kContactDebounceS = 0.1;

// Food: the robot picks up a lamp's food by stopping within the lamp's
// reach for kFoodDwellS, and delivers what it carries by stopping in the
// nest as long; passing through either moves nothing. At rest: both
// wheels slower than kRestSpeedMS, below the slowest speed a Khepera II
// can be commanded (one unit, 8 mm/s).
constexpr double kFoodDwellS = 1.0;
constexpr double kRestSpeedMS = 0.005;

// Stream tags for StreamSeed: one independent stream per noise source.
constexpr uint64_t kStreamParams = 1, kStreamSlip = 2, kStreamIr = 3, kStreamAmbient = 4;

int32_t Wrap32(int64_t v) { return static_cast<int32_t>(static_cast<uint32_t>(v)); }

std::string Fmt(const char* fmt, double a, double b, double c) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c);
  return buf;
}

}  // namespace

SimRobot::SimRobot(const World& world, uint64_t seed)
    : world_(world),
      grid_(world.map),
      slip_rng_(StreamSeed(seed, kStreamSlip)),
      ir_rng_(StreamSeed(seed, kStreamIr)),
      amb_rng_(StreamSeed(seed, kStreamAmbient)),
      white_wall_(mapping::SmoothCurveMm(world.ir.curve)),
      pose_(world.start) {
  Rng p(StreamSeed(seed, kStreamParams));
  const SlipParams& s = world_.slip;
  // Always draw, then override, so explicit values do not shift the draws.
  const double wb = p.Normal() * s.wheel_base_sigma;
  const double sl = p.Normal() * s.wheel_scale_sigma;
  const double sr = p.Normal() * s.wheel_scale_sigma;
  drawn_.wheel_base_error = s.wheel_base_error.value_or(wb);
  drawn_.left_scale_error = s.left_scale_error.value_or(sl);
  drawn_.right_scale_error = s.right_scale_error.value_or(sr);
  for (int k = 0; k < kIrCount; ++k) {
    drawn_.ir_gain[k] = std::clamp(1 + p.Normal() * world_.ir.gain_sigma, 0.5, 1.5);
    drawn_.ir_floor[k] =
        std::clamp(world_.ir.floor_mean + p.Normal() * world_.ir.floor_sigma, 0.0, 200.0);
    drawn_.ambient_dark[k] = p.Uniform(world_.ambient.dark_min, world_.ambient.dark_max);
    if (world_.ir.fixed_gain) drawn_.ir_gain[k] = (*world_.ir.fixed_gain)[k];
    if (world_.ir.fixed_floor) drawn_.ir_floor[k] = (*world_.ir.fixed_floor)[k];
  }
  true_wheel_base_m_ = world_.robot.wheel_base_m * (1 + drawn_.wheel_base_error);
  forced_ir_.fill(-1);
  in_lamp_.assign(world_.food.size(), false);
  carrying_.assign(world_.food.size(), false);
  CheckZones();
  RefreshSensors();
}

void SimRobot::SetWheelCommand(int16_t left, int16_t right) {
  cmd_left_ = left;
  cmd_right_ = right;
}

void SimRobot::Step(double dt_s) {
  const RobotParams& rp = world_.robot;
  const double unit_m_s = rp.pulse_m / 0.01;  // one speed unit = 1 pulse / 10 ms
  const double alpha = rp.speed_tau_s > 0 ? 1 - std::exp(-dt_s / rp.speed_tau_s) : 1.0;
  v_left_ += (cmd_left_ * unit_m_s - v_left_) * alpha;
  v_right_ += (cmd_right_ * unit_m_s - v_right_) * alpha;
  // The speed controller settles: within 0.05 units of the set point the
  // wheel holds it exactly (no endless exponential creep after a stop).
  if (std::fabs(v_left_ - cmd_left_ * unit_m_s) < 0.05 * unit_m_s) v_left_ = cmd_left_ * unit_m_s;
  if (std::fabs(v_right_ - cmd_right_ * unit_m_s) < 0.05 * unit_m_s)
    v_right_ = cmd_right_ * unit_m_s;
  const double dl = v_left_ * dt_s, dr = v_right_ * dt_s;
  // The encoders count wheel rotation, whatever the body does.
  enc_left_ += dl / rp.pulse_m;
  enc_right_ += dr / rp.pulse_m;
  // Ground travel: systematic scale error plus a distance-proportional random walk.
  const double k = world_.slip.noise_m_per_sqrt_m;
  const double nl = slip_rng_.Normal(), nr = slip_rng_.Normal();
  const double gl = dl * (1 + drawn_.left_scale_error) + k * std::sqrt(std::fabs(dl)) * nl;
  const double gr = dr * (1 + drawn_.right_scale_error) + k * std::sqrt(std::fabs(dr)) * nr;
  const double ds = (gl + gr) / 2, dth = (gr - gl) / true_wheel_base_m_;
  const double th_mid = pose_.theta_rad + dth / 2;
  const double tx = ds * std::cos(th_mid), ty = ds * std::sin(th_mid);
  pose_.theta_rad = khep::WrapAngle(pose_.theta_rad + dth);

  // Collisions: a disc against the grid. Rotation in place never changes the
  // disc's footprint, so only the translation is checked.
  const double r = rp.body_radius_m;
  bool blocked = false;
  const char* mode = "stop";
  if (tx != 0 || ty != 0) {
    const double pen_old = grid_.DiscContact(pose_.x_m, pose_.y_m, r).penetration_m;
    const double allowed = std::max(pen_old, kSlopM);
    const Contact c = grid_.DiscContact(pose_.x_m + tx, pose_.y_m + ty, r);
    if (c.penetration_m <= allowed) {
      pose_.x_m += tx;
      pose_.y_m += ty;
    } else {
      blocked = true;
      // Slide: drop the component into the wall.
      const double into = tx * c.nx + ty * c.ny;
      if (into < 0) {
        const double sx = tx - into * c.nx, sy = ty - into * c.ny;
        double px = pose_.x_m + sx, py = pose_.y_m + sy;
        Contact c2 = grid_.DiscContact(px, py, r);
        if (c2.penetration_m > allowed) {
          // The summed normal is not exactly the wall's: push back out.
          px += c2.nx * (c2.penetration_m - allowed);
          py += c2.ny * (c2.penetration_m - allowed);
          c2 = grid_.DiscContact(px, py, r);
        }
        if (c2.penetration_m <= allowed + 1e-9 && (sx != 0 || sy != 0)) {
          pose_.x_m = px;
          pose_.y_m = py;
          mode = "slide";
        }
      }
    }
  }
  blocked_ = blocked;
  t_s_ += dt_s;
  if (blocked) {
    if (!in_contact_)
      Log("collision",
          Fmt("x=%.4f y=%.4f theta=%.4f", pose_.x_m, pose_.y_m, pose_.theta_rad) + " mode=" + mode);
    in_contact_ = true;
    free_since_s_ = t_s_;
  } else if (in_contact_ && t_s_ - free_since_s_ >= kContactDebounceS) {
    in_contact_ = false;
  }
  CheckZones();
}

void SimRobot::CheckZones() {
  if (std::max(std::fabs(v_left_), std::fabs(v_right_)) >= kRestSpeedMS) {
    at_rest_ = false;
  } else if (!at_rest_) {
    at_rest_ = true;
    rest_since_s_ = t_s_;
  }
  const bool dwelt = at_rest_ && t_s_ - rest_since_s_ >= kFoodDwellS;
  for (size_t i = 0; i < world_.food.size(); ++i) {
    const Lamp& l = world_.food[i];
    const double d = std::hypot(pose_.x_m - l.x_m, pose_.y_m - l.y_m);
    if (dwelt && !carrying_[i] && d <= l.reach_radius_m) {
      carrying_[i] = true;
      Log("pickup", "index=" + std::to_string(i) + Fmt(" x=%.4f y=%.4f d=%.4f", l.x_m, l.y_m, d));
    }
    if (!in_lamp_[i] && d <= l.reach_radius_m) {
      in_lamp_[i] = true;
      Log("lamp", "index=" + std::to_string(i) + Fmt(" x=%.4f y=%.4f d=%.4f", l.x_m, l.y_m, d));
    } else if (in_lamp_[i] && d > 1.5 * l.reach_radius_m) {
      in_lamp_[i] = false;
    }
  }
  const Nest& n = world_.nest;
  const double dn = std::hypot(pose_.x_m - n.x_m, pose_.y_m - n.y_m);
  if (dwelt && dn <= n.radius_m) {
    std::string lamps;
    int food = 0;
    for (size_t i = 0; i < carrying_.size(); ++i) {
      if (!carrying_[i]) continue;
      lamps += (food++ ? "," : "") + std::to_string(i);
      carrying_[i] = false;
    }
    if (food > 0) {
      Log("delivery", "food=" + std::to_string(food) + " lamps=" + lamps +
                          Fmt(" x=%.4f y=%.4f d=%.4f", pose_.x_m, pose_.y_m, dn));
    }
  }
  if (!in_nest_ && dn <= n.radius_m) {
    in_nest_ = true;
    if (t_s_ > 0) Log("nest", Fmt("x=%.4f y=%.4f d=%.4f", pose_.x_m, pose_.y_m, dn));
  } else if (in_nest_ && dn > 1.5 * n.radius_m) {
    in_nest_ = false;
  }
}

void SimRobot::Teleport(const Pose2& to) {
  Log("kidnap",
      Fmt("from_x=%.4f from_y=%.4f from_theta=%.4f", pose_.x_m, pose_.y_m, pose_.theta_rad) +
          Fmt(" to_x=%.4f to_y=%.4f to_theta=%.4f", to.x_m, to.y_m, to.theta_rad));
  pose_ = to;
  pose_.theta_rad = khep::WrapAngle(pose_.theta_rad);
  in_contact_ = false;
  at_rest_ = false;  // carried there: it has not stopped there yet
  CheckZones();
}

void SimRobot::SetEncoders(int32_t left, int32_t right) {
  enc_off_left_ = left - static_cast<int64_t>(std::floor(enc_left_));
  enc_off_right_ = right - static_cast<int64_t>(std::floor(enc_right_));
}

void SimRobot::ForceIr(int k, int value) {
  if (k >= 0 && k < kIrCount) forced_ir_[k] = value;
}

int32_t SimRobot::left_pulses() const {
  return Wrap32(static_cast<int64_t>(std::floor(enc_left_)) + enc_off_left_);
}
int32_t SimRobot::right_pulses() const {
  return Wrap32(static_cast<int64_t>(std::floor(enc_right_)) + enc_off_right_);
}
double SimRobot::left_speed_units() const { return v_left_ / (world_.robot.pulse_m / 0.01); }
double SimRobot::right_speed_units() const { return v_right_ / (world_.robot.pulse_m / 0.01); }

double SimRobot::IrConeSignal(int k) const {
  const IrParams& p = world_.ir;
  const IrPose& s = p.poses[k];
  const double c = std::cos(pose_.theta_rad), sn = std::sin(pose_.theta_rad);
  const double sx = pose_.x_m + c * s.x_m - sn * s.y_m;
  const double sy = pose_.y_m + sn * s.x_m + c * s.y_m;
  const double heading = pose_.theta_rad + s.theta_rad;
  const int n = std::max(1, p.rays);
  const double half = p.cone_rad / 2;
  // Gaussian weights over the cone (sigma = half-cone / 2). Each ray's hit
  // distance is projected on the sensor axis, so a flat wall square to the
  // sensor gives exactly the table value; a post seen by one ray gives only
  // that ray's share.
  double sum = 0, wsum = 0;
  for (int j = 0; j < n; ++j) {
    const double a = n == 1 ? 0 : -half + p.cone_rad * j / (n - 1);
    const double w = n == 1 ? 1 : std::exp(-0.5 * (a / (half / 2)) * (a / (half / 2)));
    wsum += w;
    const double d = grid_.Cast(sx, sy, heading + a, p.max_range_m);
    if (d < p.max_range_m)
      sum += w * std::max(0.0, white_wall_(d * std::cos(a) * 1000.0) - p.curve_floor);
  }
  return sum / wsum;
}

double SimRobot::IrNominal(int k) const { return world_.ir.curve_floor + IrConeSignal(k); }

void SimRobot::RefreshSensors() {
  const IrParams& p = world_.ir;
  for (int k = 0; k < kIrCount; ++k) {
    const double sig = IrConeSignal(k);
    const double nm = ir_rng_.Normal(), nf = ir_rng_.Normal();
    double v =
        drawn_.ir_floor[k] + drawn_.ir_gain[k] * sig * (1 + p.mult_noise * nm) + p.floor_noise * nf;
    v = std::clamp(std::round(v), 0.0, static_cast<double>(p.saturation));
    ir_[k] = forced_ir_[k] >= 0 ? static_cast<uint16_t>(forced_ir_[k]) : static_cast<uint16_t>(v);
  }
  const AmbientParams& a = world_.ambient;
  const double c = std::cos(pose_.theta_rad), sn = std::sin(pose_.theta_rad);
  for (int k = 0; k < kIrCount; ++k) {
    const IrPose& s = p.poses[k];
    const double sx = pose_.x_m + c * s.x_m - sn * s.y_m;
    const double sy = pose_.y_m + sn * s.x_m + c * s.y_m;
    const double heading = pose_.theta_rad + s.theta_rad;
    double dark_left = 1;  // product of (1 - fraction) over the lamps
    for (const Lamp& l : world_.food) {
      const double dx = l.x_m - sx, dy = l.y_m - sy;
      const double d = std::hypot(dx, dy);
      const double cosang = d > 1e-9 ? (dx * std::cos(heading) + dy * std::sin(heading)) / d : 1;
      // Receiver directivity (UNCERTAIN): full light in front, 10 % behind.
      double g = 0.1 + 0.9 * std::max(0.0, cosang);
      if (d > 1e-9 && grid_.Cast(sx, sy, std::atan2(dy, dx), d) < d) g *= a.occlusion;
      const double gi = g * l.intensity;
      if (gi <= 0) continue;
      // Intensity scales like an inverse-square source: same light at d / sqrt(I).
      dark_left *= 1 - LampFraction(d * 1000.0 / std::sqrt(gi));
    }
    const double dark = drawn_.ambient_dark[k];
    const double nm = amb_rng_.Normal(), na = amb_rng_.Normal();
    double v = dark - (dark - a.bright) * (1 - dark_left);
    v = v * (1 + a.mult_noise * nm) + a.add_noise * na;
    ambient_[k] = static_cast<uint16_t>(std::clamp(std::round(v), 0.0, 1023.0));
  }
}

void SimRobot::Log(const std::string& kind, const std::string& detail) {
  events_.push_back(Event{t_s_, kind, detail});
}

std::vector<Event> SimRobot::TakeEvents() {
  std::vector<Event> out;
  out.swap(events_);
  return out;
}

}  // namespace khep::sim
