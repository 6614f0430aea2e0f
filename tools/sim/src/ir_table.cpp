#include "khep/sim/ir_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

#include "khep/pose.hpp"
#include "khep/sim/robot.hpp"
#include "khep/sim/world.hpp"
#include "khep/sim/world_io.hpp"

namespace khep::sim {
namespace {

constexpr int kSensor = 2;        // front left; its twin 3 reads the same
constexpr double kWallX_m = 1.0;  // the box's +x wall face
constexpr int kNominalRefreshes = 2000;
constexpr int kRefreshesPerRobot = 5;

// An empty 1.0 x 0.8 m box, 10 mm cells, 20 mm walls: the wall faces lie
// exactly on x = 0, 1.0 and y = 0, 0.8.
mapping::MapImage Box() {
  mapping::MapImage m;
  const int wall = 2;
  m.resolution_m = 0.01;
  m.width = 100 + 2 * wall;
  m.height = 80 + 2 * wall;
  m.origin_x_m = -0.02;
  m.origin_y_m = -0.02;
  m.cells.assign(static_cast<size_t>(m.width) * m.height, mapping::kMapFree);
  for (int iy = 0; iy < m.height; ++iy)
    for (int ix = 0; ix < m.width; ++ix)
      if (ix < wall || iy < wall || ix >= m.width - wall || iy >= m.height - wall)
        m.cells[static_cast<size_t>(iy) * m.width + ix] = mapping::kMapOccupied;
  return m;
}

struct Moments {
  double n = 0, sum = 0, sum2 = 0;
  void Add(double v) {
    n += 1;
    sum += v;
    sum2 += v * v;
  }
  double mean() const { return n > 0 ? sum / n : 0; }
  double sd() const { return n > 1 ? std::sqrt(std::max(0.0, sum2 / n - mean() * mean())) : 0; }
};

}  // namespace

void PrintIrTable(std::ostream& out, uint64_t seed, int robots, const std::string& robot_path) {
  World defaults = MakeWorld(Box(), Pose2{0.5, 0.4, 0});
  if (!robot_path.empty()) LoadRobotFile(robot_path, &defaults);
  const IrPose& pose = defaults.ir.poses[kSensor];
  char line[160];
  if (robot_path.empty())
    out << "IR model against its curve (default: the rnr-sdk white-sheet table of "
           "khepera2-hardware.md section 3):\n";
  else
    out << "IR model of robot " << defaults.robot_name << " (" << robot_path
        << ") against its curve (the 'table' column):\n";
  out << "sensor " << kSensor << " facing a flat white wall; " << defaults.ir.rays << " rays over "
      << std::lround(defaults.ir.cone_rad * kRadToDeg) << " deg; "
      << (robot_path.empty() ? "default " : "") << "noise " << defaults.ir.mult_noise * 100
      << " % x signal + " << defaults.ir.floor_noise << " counts; spread gain N(1, "
      << defaults.ir.gain_sigma << "), floor N(" << defaults.ir.floor_mean << ", "
      << defaults.ir.floor_sigma << "); seed " << seed << "\n";
  std::snprintf(line, sizeof(line), "%5s %6s %9s | %9s %6s | %9s %6s\n", "d_mm", "table", "model",
                "nominal", "sd", "robots", "sd");
  out << line;
  std::snprintf(line, sizeof(line), "%5s %6s %9s | %9s %6s | %9s %6s\n", "", "", "noiseless",
                "mean", "", "mean", "");
  out << line;
  // One row per point of the curve that a reading can show (the contact
  // point above the ADC range is left out).
  for (const mapping::IrCurvePoint& pt : defaults.ir.curve.points()) {
    if (pt.raw > defaults.ir.saturation) continue;
    const double d_mm = pt.distance_um / 1000.0;
    // Sensor kSensor at d_mm from the wall, the robot facing +x.
    const Pose2 at{kWallX_m - pose.x_m - d_mm / 1000.0, 0.4, 0};
    World nominal = defaults;
    nominal.start = at;
    nominal.ir.gain_sigma = 0;
    nominal.ir.floor_sigma = 0;
    SimRobot one(nominal, seed);
    Moments noisy;
    for (int i = 0; i < kNominalRefreshes; ++i) {
      one.RefreshSensors();
      noisy.Add(one.ir()[kSensor]);
    }
    World spread = defaults;
    spread.start = at;
    Moments fleet;
    for (int r = 0; r < robots; ++r) {
      SimRobot robot(spread, seed + 1 + static_cast<uint64_t>(r));
      for (int i = 0; i < kRefreshesPerRobot; ++i) {
        robot.RefreshSensors();
        fleet.Add(robot.ir()[kSensor]);
      }
    }
    std::snprintf(line, sizeof(line), "%5.0f %6d %9.1f | %9.1f %6.1f | %9.1f %6.1f\n", d_mm, pt.raw,
                  one.IrNominal(kSensor), noisy.mean(), noisy.sd(), fleet.mean(), fleet.sd());
    out << line;
  }
  std::snprintf(line, sizeof(line),
                "nominal: gain 1, floor %d, %d refreshes; robots: %d, each its own gain and "
                "floor, %d refreshes each; readings clipped to 0..%d\n",
                defaults.ir.curve_floor, kNominalRefreshes, robots, kRefreshesPerRobot,
                defaults.ir.saturation);
  out << line;
}

}  // namespace khep::sim
