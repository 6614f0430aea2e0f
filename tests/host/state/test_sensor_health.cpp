// The IR health monitor on scripted telemetry: readings made as the hardware
// sheet (section 3) describes a sensor, floor + gain * signal * (1 + 10 %
// noise) + 5 counts of floor noise, rounded and clamped to 0..1023, with
// per-sensor gains and floors at the sheet's extremes, on odometry that
// turns and drives. A stuck sensor (1023) is flagged within a bounded robot
// time; a dead one (0) beside walls its neighbours see is flagged; healthy
// sensors are never flagged, also a floor-0 one in open space, a low-gain
// one, and two saturated ones pushing a wall on slipping wheels; a flagged
// sensor that varies again is trusted again.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>

#include "khep/app/world_info.hpp"
#include "khep/control/avoidance.hpp"
#include "khep/localisation/localiser.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/pose.hpp"
#include "khep/state/sensor_health.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::state::IrFault;
using khep::state::IrHealthMonitor;

using khep::kPi;
constexpr uint32_t kPeriodMs = 20;

// Seeded normal deviates (test only).
class Noise {
 public:
  explicit Noise(uint64_t seed) : s_(seed * 0x9E3779B97F4A7C15ull + 1) {}
  double Uniform() {
    s_ ^= s_ << 13;
    s_ ^= s_ >> 7;
    s_ ^= s_ << 17;
    return (static_cast<double>(s_ >> 11) + 0.5) / 9007199254740992.0;
  }
  double Normal() { return std::sqrt(-2 * std::log(Uniform())) * std::cos(2 * kPi * Uniform()); }

 private:
  uint64_t s_;
};

// Gains and floors at the sheet's extremes: sensor 1 has floor 0 (reads
// exactly 0 about half the time in open space), 4 a gain of 0.5, 6 the
// highest floor.
constexpr double kGain[8] = {1.0, 0.85, 1.15, 0.9, 0.5, 1.3, 1.0, 1.1};
constexpr double kFloor[8] = {80, 0, 120, 40, 60, 160, 200, 20};

uint16_t Reading(int k, double signal, Noise* n) {
  double v = kFloor[k] + kGain[k] * signal * (1 + 0.10 * n->Normal()) + 5 * n->Normal();
  v = std::round(v);
  return static_cast<uint16_t>(v < 0 ? 0 : (v > 1023 ? 1023 : v));
}

// The nominal reflected signal of a white wall at d mm (the sheet's
// figures: 920 at 10 mm, 370 at 20, 110 at 40, 0 beyond 100).
double WallSignal(double d_mm) {
  if (d_mm >= 100) return 0;
  return 920.0 * std::exp(-(d_mm - 10) / 10.9);
}

// The monitor with the IR floors it is given, kept as khep::state's Tracker
// keeps them (control::IrBaseline over the raw readings).
struct Monitor : IrHealthMonitor {
  using IrHealthMonitor::IrHealthMonitor;
  khep::control::IrBaseline floor;
};

struct Robot {
  double x_mm = 0, y_mm = 0, th_rad = 0;
  uint64_t t_ms = 0;
};

// Runs the monitor for duration_ms: every step the robot moves by v (mm/s)
// and w (rad/s) given by motion(t_ms), and sensor k reads
// reading(k, t_ms, noise). Stops early when stop() says so; returns the
// mission time at the end.
uint64_t Run(
    Monitor* m, Robot* r, uint64_t duration_ms,
    const std::function<void(uint64_t, double*, double*)>& motion,
    const std::function<uint16_t(int, uint64_t, Noise*)>& reading, Noise* noise,
    const std::function<bool()>& stop = [] { return false; }, uint8_t wall_mask = 0) {
  const uint64_t end = r->t_ms + duration_ms;
  while (r->t_ms < end) {
    double v = 0, w = 0;
    motion(r->t_ms, &v, &w);
    const double dt = kPeriodMs / 1000.0;
    r->th_rad += w * dt;
    r->x_mm += v * dt * std::cos(r->th_rad);
    r->y_mm += v * dt * std::sin(r->th_rad);
    r->t_ms += kPeriodMs;
    uint16_t raw[8];
    for (int k = 0; k < 8; k++) raw[k] = reading(k, r->t_ms, noise);
    double turns = r->th_rad / (2 * kPi);
    turns -= std::floor(turns);
    const uint32_t h =
        static_cast<uint32_t>(static_cast<uint64_t>(turns * 4294967296.0) & 0xffffffffu);
    khep::control::IrReadings ir{};
    for (int k = 0; k < 8; k++) ir[k] = raw[k];
    m->floor.Update(ir, kPeriodMs);
    const khep::control::IrSignals signal = m->floor.Signals(ir);
    m->Update(r->t_ms, static_cast<int32_t>(std::lround(r->x_mm * 1000)),
              static_cast<int32_t>(std::lround(r->y_mm * 1000)), h, raw, signal.data(), wall_mask);
    if (stop()) break;
  }
  return r->t_ms;
}

// A mission-like drive: along a wall on the left (sensors 0, 1 see it at
// 15..40 mm, varying), a turn in place every 10 s, a wall ahead now and
// then (2, 3 and the diagonals see it), rear sensors mostly clear.
void Mission(uint64_t t, double* v, double* w) {
  const uint64_t phase = t % 10000;
  if (phase < 7000) {
    *v = 60;
    *w = 0.2 * std::sin(t / 1500.0);
  } else {
    *v = 0;
    *w = 1.5;
  }
}
double MissionSignal(int k, uint64_t t) {
  const double side_mm = 27 + 12 * std::sin(t / 2300.0);  // wall on the left
  const double front_mm = 15 + 75 * (0.5 + 0.5 * std::sin(t / 3100.0));
  switch (k) {
    case 0:
      return WallSignal(side_mm);
    case 1:
      return WallSignal(side_mm * 1.4) + 0.3 * WallSignal(front_mm * 1.4);
    case 2:
    case 3:
      return WallSignal(front_mm);
    case 4:
      return WallSignal(front_mm * 1.4);
    case 5:
      return 0;
    case 6:
      return WallSignal(80 + 40 * std::sin(t / 5000.0));
    default:
      return WallSignal(side_mm * 2.5);
  }
}

void ExpectNoFlags(const IrHealthMonitor& m) {
  for (int k = 0; k < 8; k++) {
    if (m.stuck_flags(k) + m.dead_flags(k) != 0) {
      fail_msg("healthy sensor %d flagged: %s", k,
               khep::state::IrHealthEventText(m.events().front()).c_str());
    }
  }
  assert_int_equal(m.ignored_mask(), 0);
  assert_true(m.events().empty());
}

// Ten minutes of healthy sensors along walls, in open space, turning: no
// flag, whatever the seed.
void test_healthy_never_flagged(void** state) {
  (void)state;
  for (uint64_t seed = 1; seed <= 5; seed++) {
    Monitor m;
    Robot r;
    Noise n(seed);
    Run(
        &m, &r, 600000, Mission,
        [](int k, uint64_t t, Noise* nz) { return Reading(k, MissionSignal(k, t), nz); }, &n);
    ExpectNoFlags(m);
  }
}

// The floor-0 sensor in open space (0 about half the time) and all the
// others with nothing in view, while the map insists on walls in front of
// every sensor and the robot turns for ever: floor noise is variation.
void test_floor_zero_open_space_not_dead(void** state) {
  (void)state;
  Monitor m;
  Robot r;
  Noise n(7);
  Run(
      &m, &r, 300000,
      [](uint64_t, double* v, double* w) {
        *v = 30;
        *w = 1.0;
      },
      [](int k, uint64_t, Noise* nz) { return Reading(k, 0, nz); }, &n, [] { return false; }, 0xff);
  ExpectNoFlags(m);
}

// Pushing a wall on slipping wheels (the encoders count, the body stays):
// the two front sensors saturated at 1023, unchanged, for 8 s at 100 mm/s
// of odometry; no turn. Not flagged: driving needs a metre.
void test_pushing_a_wall_not_stuck(void** state) {
  (void)state;
  Monitor m;
  Robot r;
  Noise n(3);
  Run(
      &m, &r, 8000,
      [](uint64_t, double* v, double* w) {
        *v = 100;
        *w = 0;
      },
      [](int k, uint64_t, Noise* nz) {
        return Reading(k, k == 2 || k == 3 ? 2000 : (k == 1 || k == 4 ? 300 : 0), nz);
      },
      &n);
  ExpectNoFlags(m);
}

// Sliding along a wall on the left for 30 s (1.8 m, no turn): sensor 0
// saturated and unchanged, its neighbour 1 seeing the wall: not stuck. The
// same drive with 1 in open space: sensor 0 is stuck (proved by a metre of
// driving while the neighbours disagree).
void test_sliding_along_a_wall_not_stuck(void** state) {
  (void)state;
  {
    Monitor m;
    Robot r;
    Noise n(19);
    Run(
        &m, &r, 30000,
        [](uint64_t, double* v, double* w) {
          *v = 60;
          *w = 0;
        },
        [](int k, uint64_t, Noise* nz) {
          return Reading(k, k == 0 ? 3000 : (k == 1 ? 450 : 0), nz);
        },
        &n);
    ExpectNoFlags(m);
  }
  Monitor m;
  Robot r;
  Noise n(19);
  const uint64_t t = Run(
      &m, &r, 30000,
      [](uint64_t, double* v, double* w) {
        *v = 60;
        *w = 0;
      },
      [](int k, uint64_t, Noise* nz) { return k == 0 ? uint16_t{1023} : Reading(k, 0, nz); }, &n,
      [&m] { return m.ignored_mask() != 0; });
  assert_int_equal(m.fault(0), static_cast<int>(IrFault::kStuck));
  assert_true(t >= 16000 && t <= 17500);  // a metre at 60 mm/s
}

// A stuck sensor while the robot turns and drives (the mission with a
// phantom wall turns away from it): flagged within 20 s of robot time
// (this drive turns 360 deg in about 12 s),
// the only one, ignored; its value and the time are in the event.
void test_stuck_detected(void** state) {
  (void)state;
  for (int stuck : {2, 5, 7}) {
    Monitor m;
    Robot r;
    Noise n(11);
    const uint64_t t_end = Run(
        &m, &r, 20000, Mission,
        [stuck](int k, uint64_t t, Noise* nz) {
          return k == stuck ? uint16_t{1023} : Reading(k, MissionSignal(k, t), nz);
        },
        &n, [&m] { return m.ignored_mask() != 0; });
    assert_int_equal(m.fault(stuck), static_cast<int>(IrFault::kStuck));
    assert_int_equal(m.ignored_mask(), 1u << stuck);
    assert_int_equal(m.events().size(), 1);
    assert_int_equal(m.events()[0].sensor, stuck);
    assert_int_equal(m.events()[0].value_raw, 1023);
    assert_int_equal(m.events()[0].t_ms, t_end);
    assert_true(t_end < 20000);
    for (int k = 0; k < 8; k++) {
      if (k != stuck) assert_int_equal(m.fault(k), static_cast<int>(IrFault::kNone));
    }
  }
}

// A dead sensor (0) beside walls its neighbours see: flagged dead within
// 30 s; the healthy ones are not.
void test_dead_detected(void** state) {
  (void)state;
  for (int dead : {1, 3}) {
    Monitor m;
    Robot r;
    Noise n(5);
    const uint64_t t_end = Run(
        &m, &r, 30000, Mission,
        [dead](int k, uint64_t t, Noise* nz) {
          return k == dead ? uint16_t{0} : Reading(k, MissionSignal(k, t), nz);
        },
        &n, [&m] { return m.ignored_mask() != 0; });
    assert_int_equal(m.fault(dead), static_cast<int>(IrFault::kDead));
    assert_int_equal(m.ignored_mask(), 1u << dead);
    assert_int_equal(m.events().size(), 1);
    assert_int_equal(m.events()[0].value_raw, 0);
    assert_true(t_end < 30000);
  }
}

// A sensor that reads 0 in open space (a floor of 0 and no noise: it could
// be dead, nothing shows it) beside a stuck neighbour that reads 1023 (a
// "wall" that is not there): the stuck one is flagged (late here: ten
// turns), the quiet one is not taken for dead on the stuck one's word.
void test_stuck_neighbour_is_no_witness(void** state) {
  (void)state;
  khep::state::IrHealthParams p;
  p.turn_mdeg = 3600000;  // the stuck one flagged late: ten turns
  Monitor m(p);
  Robot r;
  Noise n(23);
  Run(
      &m, &r, 120000, Mission,
      [](int k, uint64_t, Noise* nz) {
        if (k == 2) return uint16_t{1023};
        return k == 3 ? uint16_t{0} : Reading(k, 0, nz);
      },
      &n);
  assert_int_equal(m.fault(2), static_cast<int>(IrFault::kStuck));
  assert_int_equal(m.fault(3), static_cast<int>(IrFault::kNone));
  assert_int_equal(m.dead_flags(3), 0);
}

// A dead sensor with no wall in view of anything, and no map: nothing to
// judge it by, so not flagged (a healthy floor-0 sensor could read so too,
// if its noise were smaller).
void test_dead_without_evidence_not_flagged(void** state) {
  (void)state;
  Monitor m;
  Robot r;
  Noise n(9);
  Run(
      &m, &r, 120000, Mission,
      [](int k, uint64_t, Noise* nz) { return k == 3 ? uint16_t{0} : Reading(k, 0, nz); }, &n);
  assert_int_equal(m.ignored_mask(), 0);
  // The map's evidence alone (a confident estimate with a wall ahead of
  // sensor 3) is enough.
  Run(
      &m, &r, 120000, Mission,
      [](int k, uint64_t, Noise* nz) { return k == 3 ? uint16_t{0} : Reading(k, 0, nz); }, &n,
      [&m] { return m.ignored_mask() != 0; }, 1u << 3);
  assert_int_equal(m.fault(3), static_cast<int>(IrFault::kDead));
}

// Stuck, flagged, then working again: trusted again within a second of
// plausible readings; flagged time counted; stuck again later is flagged
// again.
void test_recovery(void** state) {
  (void)state;
  Monitor m;
  Robot r;
  Noise n(13);
  bool broken = true;
  auto reading = [&broken](int k, uint64_t t, Noise* nz) {
    return k == 2 && broken ? uint16_t{1023} : Reading(k, MissionSignal(k, t), nz);
  };
  Run(&m, &r, 20000, Mission, reading, &n, [&m] { return m.ignored_mask() != 0; });
  assert_int_equal(m.fault(2), static_cast<int>(IrFault::kStuck));
  const uint64_t flagged_at = r.t_ms;
  // Still stuck for 10 s: stays flagged.
  Run(&m, &r, 10000, Mission, reading, &n);
  assert_int_equal(m.ignored_mask(), 1u << 2);
  broken = false;
  const uint64_t fixed_at = r.t_ms;
  const uint64_t back =
      Run(&m, &r, 5000, Mission, reading, &n, [&m] { return m.ignored_mask() == 0; });
  assert_int_equal(m.fault(2), static_cast<int>(IrFault::kNone));
  assert_true(back - fixed_at <= 1000);
  assert_int_equal(m.recoveries(2), 1);
  assert_int_equal(m.events().size(), 2);
  assert_int_equal(m.events()[1].fault, static_cast<int>(IrFault::kNone));
  assert_int_equal(m.flagged_ms(2), back - flagged_at);
  // Healthy for a minute: nothing new.
  Run(&m, &r, 60000, Mission, reading, &n);
  assert_int_equal(m.events().size(), 2);
  broken = true;
  Run(&m, &r, 20000, Mission, reading, &n, [&m] { return m.ignored_mask() != 0; });
  assert_int_equal(m.stuck_flags(2), 2);
}

// A flagged stuck sensor that flickers now and then (one odd sample every
// 2 s) is not trusted again.
void test_flicker_does_not_recover(void** state) {
  (void)state;
  Monitor m;
  Robot r;
  Noise n(17);
  bool flicker = false;
  auto reading = [&flicker](int k, uint64_t t, Noise* nz) {
    if (k == 2) return flicker && t % 2000 == 0 ? uint16_t{600} : uint16_t{1023};
    return Reading(k, MissionSignal(k, t), nz);
  };
  Run(&m, &r, 20000, Mission, reading, &n, [&m] { return m.ignored_mask() != 0; });
  assert_int_equal(m.fault(2), static_cast<int>(IrFault::kStuck));
  flicker = true;
  Run(&m, &r, 60000, Mission, reading, &n);
  assert_int_equal(m.fault(2), static_cast<int>(IrFault::kStuck));
  assert_int_equal(m.recoveries(2), 0);
}

// The same telemetry gives the same events (robot time only).
void test_deterministic(void** state) {
  (void)state;
  std::string a[2];
  for (std::string& s : a) {
    Monitor m;
    Robot r;
    Noise n(21);
    Run(
        &m, &r, 60000, Mission,
        [](int k, uint64_t t, Noise* nz) {
          return k == 4 ? uint16_t{1023} : Reading(k, MissionSignal(k, t), nz);
        },
        &n);
    for (const auto& e : m.events()) s += khep::state::IrHealthEventText(e) + "\n";
  }
  assert_true(!a[0].empty());
  assert_string_equal(a[0].c_str(), a[1].c_str());
}

// Localiser::SetIgnoredSensors: a masked sensor is left out exactly as a
// saturated reading is (the same estimates, update by update, whatever the
// masked sensor reads), and leaving it unmasked with a dead reading gives
// other estimates.
void test_localiser_mask(void** state) {
  (void)state;
  namespace loc = khep::localisation;
  const khep::app::WorldInfo w = khep::app::LoadWorldInfo("../tools/sim/worlds/iar2016.yaml");
  const khep::mapping::CellMap map = khep::mapping::ToCellMap(w.map);
  loc::LocaliserConfig cfg;
  loc::Localiser masked(map, cfg), saturated(map, cfg), unmasked(map, cfg);
  const loc::Pose start{static_cast<int32_t>(std::lround(w.start_x_m * 1e6)),
                        static_cast<int32_t>(std::lround(w.start_y_m * 1e6)), 0};
  for (loc::Localiser* l : {&masked, &saturated, &unmasked}) l->StartAt(start);
  masked.SetIgnoredSensors(1u << 3);
  assert_int_equal(masked.ignored_sensors(), 1u << 3);
  assert_int_equal(saturated.ignored_sensors(), 0);
  Noise n(3);
  bool differs = false;
  for (uint32_t i = 0; i < 400; i++) {
    // Odometry: 1 mm forward per step in the start heading, a slow turn.
    const loc::Pose odom{static_cast<int32_t>(i * 1000), 0, i * (1u << 22)};
    uint16_t a[8], b[8], c[8];
    for (int k = 0; k < 8; k++) a[k] = b[k] = c[k] = Reading(k, 0, &n);
    a[3] = 0;
    b[3] = 1023;
    c[3] = 0;
    const bool ra = masked.Update(i * 20, odom, a, 8);
    const bool rb = saturated.Update(i * 20, odom, b, 8);
    unmasked.Update(i * 20, odom, c, 8);
    assert_int_equal(ra, rb);
    const loc::Estimate& ea = masked.estimate();
    const loc::Estimate& eb = saturated.estimate();
    assert_int_equal(ea.mean.x_um, eb.mean.x_um);
    assert_int_equal(ea.mean.y_um, eb.mean.y_um);
    assert_int_equal(ea.mean.theta, eb.mean.theta);
    assert_int_equal(ea.cov_xx_um2, eb.cov_xx_um2);
    assert_int_equal(ea.particles, eb.particles);
    const loc::Estimate& ec = unmasked.estimate();
    differs = differs || ec.mean.x_um != ea.mean.x_um || ec.mean.theta != ea.mean.theta ||
              ec.cov_xx_um2 != ea.cov_xx_um2;
  }
  assert_true(masked.updates() > 100);
  assert_true(differs);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_healthy_never_flagged),
      cmocka_unit_test(test_floor_zero_open_space_not_dead),
      cmocka_unit_test(test_pushing_a_wall_not_stuck),
      cmocka_unit_test(test_sliding_along_a_wall_not_stuck),
      cmocka_unit_test(test_stuck_detected),
      cmocka_unit_test(test_dead_detected),
      cmocka_unit_test(test_stuck_neighbour_is_no_witness),
      cmocka_unit_test(test_dead_without_evidence_not_flagged),
      cmocka_unit_test(test_recovery),
      cmocka_unit_test(test_flicker_does_not_recover),
      cmocka_unit_test(test_deterministic),
      cmocka_unit_test(test_localiser_mask),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
