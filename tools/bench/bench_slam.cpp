// khep-bench slam: W-SLAM-IR of tools/bench/README.md.
//
// W-AMCL-IR's map and circle (two loops), read by the eight Khepera IR
// sensors at their mounting poses (KheperaIrSensorPoses) with exact ray
// casts through the rnr-sdk response curve, exact odometry; RbpfSlam with
// its defaults but an update at every 2 mm step (update_travel_um 1500),
// seed 1, N = 30 and 100. 20 warm-up steps, then 1420 timed updates;
// medians per update, and the distinct tiles the particles hold at the end.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench.hpp"
#include "bench_arena.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/mapping/ir_response.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/pose.hpp"
#include "khep/slam/rbpf_slam.hpp"

namespace {

using khep::bench::NowUs;
using khep::bench::Summarise;
using khep::bench::arena::CastM;
using khep::bench::arena::DefaultMapPath;
using khep::bench::arena::TruthPath;
using khep::bench::arena::TruthStep;
namespace loc = khep::localisation;
namespace map = khep::mapping;

int RunSlam(int argc, char** argv) {
  std::vector<uint32_t> ns = {30, 100};
  map::MapImage image;
  std::string map_path;
  if (const int rc = khep::bench::arena::ArenaSetup("slam", argc, argv, &ns, &image, &map_path))
    return rc;
  constexpr int kWarmup = 20, kTimed = 1420;
  const std::vector<loc::IrSensorPose> sensors = loc::KheperaIrSensorPoses();
  const map::IrResponse curve;
  const std::vector<TruthStep> path = TruthPath(kWarmup + kTimed);
  // Readings along the path: each sensor's exact cast, 80 counts (the
  // curve's far value, "nothing") beyond 60 mm.
  std::vector<std::vector<uint16_t>> scans(path.size(), std::vector<uint16_t>(sensors.size()));
  for (size_t k = 0; k < path.size(); k++) {
    const TruthStep& s = path[k];
    for (size_t j = 0; j < sensors.size(); j++) {
      const double mx = sensors[j].x_um * 1e-6, my = sensors[j].y_um * 1e-6;
      const double sx = s.x + std::cos(s.theta) * mx - std::sin(s.theta) * my;
      const double sy = s.y + std::sin(s.theta) * mx + std::cos(s.theta) * my;
      const double d = CastM(image, sx, sy, s.theta + khep::RadFromAngle32(sensors[j].theta), 0.06);
      scans[k][j] =
          d < 0 ? 80
                : static_cast<uint16_t>(curve.RawAt(static_cast<int32_t>(std::lround(d * 1e6))));
    }
  }
  std::printf("workload W-SLAM-IR (tools/bench/README.md)\n");
  std::printf("  map %s: %d x %d cells at %.3f m\n", map_path.c_str(), image.width, image.height,
              image.resolution_m);
  std::printf(
      "  path: W-AMCL-IR's circle, 2 mm + 0.5 deg per step; %d warm-up + %d timed updates\n",
      kWarmup, kTimed);
  std::printf(
      "  sensors: the 8 Khepera IR sensors (Webots poses), exact casts to 60 mm through\n"
      "           the rnr-sdk curve, 80 counts beyond; odometry exact\n");
  for (uint32_t n : ns) {
    khep::slam::SlamParams p;
    p.particles = n;
    p.seed = 1;
    p.update_travel_um = 1500;  // every 2 mm step
    khep::slam::RbpfSlam slam(p, curve);
    slam.Start(khep::FxFromPose({path[0].x, path[0].y, path[0].theta}));
    std::vector<double> update;
    double err_sum = 0;
    for (size_t k = 0; k < path.size(); k++) {
      const loc::Pose odom = khep::FxFromPose({path[k].x, path[k].y, path[k].theta});
      const double t0 = NowUs();
      const bool ran = slam.Update(odom, scans[k].data(), static_cast<int>(sensors.size()), 0);
      const double t1 = NowUs();
      if (k > static_cast<size_t>(kWarmup) && ran) {
        update.push_back(t1 - t0);
        const loc::Pose& m = slam.estimate().mean;
        err_sum += std::hypot(m.x_um * 1e-6 - path[k].x, m.y_um * 1e-6 - path[k].y);
      }
    }
    const auto s = Summarise(update);
    std::printf("  N = %u\n", n);
    std::printf("    update    median %9.1f us   min %9.1f   max %9.1f   (runs %zu)\n", s.median,
                s.min, s.max, s.runs);
    std::printf("    distinct tiles at the end %.2f MB; resamplings %llu\n",
                slam.distinct_tile_bytes() / 1e6,
                static_cast<unsigned long long>(slam.resamples()));
    std::printf("    mean position error over the timed updates %.1f mm (sanity, not a target)\n",
                update.empty() ? 0.0 : err_sum / static_cast<double>(update.size()) * 1000);
  }
  return 0;
}

}  // namespace

KHEP_BENCH("slam", "W-SLAM-IR: fixed-point IR SLAM update at N = 30 and 100", RunSlam);
