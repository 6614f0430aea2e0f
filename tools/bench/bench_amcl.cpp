// khep-bench amcl: W-AMCL-IR of ../shared/bench/WORKLOADS.md.
//
// Map amcl-ir-arena.yaml (loaded through khep::mapping's map_server reader),
// a counter-clockwise circle of 2 mm / 0.5 deg steps, 8 noise-free IR beams
// from the robot centre (90, 45, 10, -10, -45, -90, 180, 180 deg, 0.06 m),
// fed to the filter as the raw values the response curve gives for the cast
// distances (0 for "nothing within range"). Fixed N (no KLD, no injection),
// start cloud N(truth, 20 mm, 10 deg), seed 1, resampling on every update.
// 20 warm-up steps, then 720 timed updates; medians per update and phase.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench.hpp"
#include "bench_arena.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/odom_motion_model.hpp"
#include "khep/localisation/particle_filter.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/mapping/ir_response.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/pose.hpp"

namespace {

using khep::bench::NowUs;
using khep::bench::Summarise;
namespace loc = khep::localisation;
namespace map = khep::mapping;

using khep::kPi;
using khep::bench::arena::CastM;
using khep::bench::arena::DefaultMapPath;
using khep::bench::arena::kDeg;
using khep::bench::arena::TruthPath;
using khep::bench::arena::TruthStep;

loc::Pose ToPose(const TruthStep& s) { return khep::FxFromPose({s.x, s.y, s.theta}); }

void PrintStats(const char* label, const std::vector<double>& v) {
  const auto s = Summarise(v);
  std::printf("    %-9s median %9.1f us   min %9.1f   max %9.1f   (runs %zu)\n", label, s.median,
              s.min, s.max, s.runs);
}

int RunAmcl(int argc, char** argv) {
  std::vector<uint32_t> ns = {100, 1000, 10000};
  map::MapImage image;
  std::string map_path;
  if (const int rc = khep::bench::arena::ArenaSetup("amcl", argc, argv, &ns, &image, &map_path))
    return rc;
  constexpr int kWarmup = 20, kTimed = 720;
  constexpr double kMaxRange = 0.06;
  const double beam_deg[8] = {90, 45, 10, -10, -45, -90, 180, 180};

  const double t_build0 = NowUs();
  loc::BeamMapParams bp;
  bp.max_range_um = 60000;
  bp.cone_rays = 1;  // the workload's beams are single noise-free rays
  const loc::BeamMap beam_map(map::ToCellMap(image), bp);
  const double t_build = NowUs() - t_build0;

  loc::IrBeamParams ip;
  ip.sensors.clear();
  for (double d : beam_deg)
    ip.sensors.push_back({0, 0, loc::Angle32FromMdeg(std::lround(d * 1000))});
  ip.max_range_um = 60000;
  const map::IrResponse curve;
  const loc::IrBeamModel ir(&beam_map, curve, ip);
  const loc::OdomMotionModel motion;

  // Readings along the path, in the filter's input form.
  const std::vector<TruthStep> path = TruthPath(kWarmup + kTimed);
  std::vector<loc::IrBeamModel::Input> scans(path.size());
  for (size_t k = 0; k < path.size(); k++) {
    scans[k].count = 8;
    for (int j = 0; j < 8; j++) {
      const double d =
          CastM(image, path[k].x, path[k].y, path[k].theta + beam_deg[j] * kDeg, kMaxRange);
      scans[k].raw[j] =
          d < 0 ? 0
                : static_cast<uint16_t>(curve.RawAt(static_cast<int32_t>(std::lround(d * 1e6))));
    }
  }

  std::printf("workload W-AMCL-IR (../shared/bench/WORKLOADS.md)\n");
  std::printf("  map %s: %d x %d cells at %.3f m\n", map_path.c_str(), image.width, image.height,
              image.resolution_m);
  std::printf(
      "  path: CCW circle, 2 mm + 0.5 deg per step, R = %.4f m; %d warm-up + %d timed updates\n",
      0.002 / (2 * std::sin(0.25 * kDeg)), kWarmup, kTimed);
  std::printf(
      "  beams: 8 from the centre at 90 45 10 -10 -45 -90 180 180 deg, max 0.06 m, noise-free,\n"
      "         as raw IR values via the rnr-sdk response curve (0 = nothing in range)\n");
  std::printf(
      "  filter: fixed N (KLD off, injection off), start N(truth, 20 mm, 10 deg), seed 1,\n"
      "         resample every update (low-variance); motion alphas %.2f %.2f %.2f %.2f\n",
      motion.params().alpha1 / 65536.0, motion.params().alpha2 / 65536.0,
      motion.params().alpha3 / 65536.0, motion.params().alpha4 / 65536.0);
  std::printf("  ray table: %d headings, %.1f MB, built in %.0f ms (not timed below)\n",
              1 << beam_map.dir_bits(), beam_map.memory_bytes() / 1e6, t_build / 1000);

  for (uint32_t n : ns) {
    loc::FilterParams fp;
    fp.seed = 1;
    fp.kld = false;
    fp.alpha_fast = 0;
    fp.n_min = 1;
    fp.n_max = std::max<uint32_t>(n, 1);
    loc::ParticleFilter pf(fp);
    pf.InitGaussian(ToPose(path[0]), 20000, 174533, n);
    std::vector<double> total, t_motion, t_sensor, t_resample;
    double err_sum = 0;
    for (int k = 1; k <= kWarmup + kTimed; k++) {
      const loc::OdomMotionModel::Input u{ToPose(path[static_cast<size_t>(k - 1)]),
                                          ToPose(path[static_cast<size_t>(k)])};
      const double t0 = NowUs();
      pf.Predict(motion, u);
      const double t1 = NowUs();
      pf.Correct(ir, scans[static_cast<size_t>(k)]);
      const double t2 = NowUs();
      pf.ResampleNoInjection(true);
      const double t3 = NowUs();
      if (k > kWarmup) {
        t_motion.push_back(t1 - t0);
        t_sensor.push_back(t2 - t1);
        t_resample.push_back(t3 - t2);
        total.push_back(t3 - t0);
        const loc::Estimate e = pf.ComputeEstimate(0);
        err_sum += std::hypot(e.mean.x_um * 1e-6 - path[static_cast<size_t>(k)].x,
                              e.mean.y_um * 1e-6 - path[static_cast<size_t>(k)].y);
      }
    }
    std::printf("  N = %u\n", n);
    PrintStats("update", total);
    PrintStats("motion", t_motion);
    PrintStats("sensor", t_sensor);
    PrintStats("resample", t_resample);
    std::printf("    mean position error over the timed updates %.1f mm (sanity, not a target)\n",
                err_sum / kTimed * 1000);
  }
  return 0;
}

}  // namespace

KHEP_BENCH("amcl", "W-AMCL-IR: fixed-point IR AMCL update at N = 100, 1000, 10000", RunAmcl);
