// coastal (ours, not a workload of ../shared/bench/WORKLOADS.md): coastal
// planning (host/planning/coastal.hpp) on the committed arenas. Per map:
// the localisability layer's build (localisation/localisability.hpp, from
// the localiser's 5-ray cone table and beam model, the table's own build
// apart), then 20 timed queries each of plain A* (the route costmap: 55 mm
// inflation and the wall cost) and of the coastal search at budgets of
// 25 mm (the nest leg) and 40 mm (any leg), between the cells nearest 15 %
// and 85 % of the map's extent (a diagonal across the arena), with each
// path's length and largest pose spread. Times are per query, this
// thread's CPU and wall time, medians.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "bench.hpp"
#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/localisability.hpp"
#include "khep/localisation/localiser.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/mapping/ir_response.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/planning/astar.hpp"
#include "khep/planning/coastal.hpp"
#include "khep/planning/costmap.hpp"

namespace khep::bench {
namespace {

namespace pl = khep::planning;
namespace loc = khep::localisation;

constexpr int kQueries = 20;

// tools/sim/worlds/maps from the repository root, else relative to this
// source file's repository.
std::string WorldsDir() {
  if (FILE* f = std::fopen("tools/sim/worlds/maps/iar2016.yaml", "rb")) {
    std::fclose(f);
    return "tools/sim/worlds/maps";
  }
  std::string src = __FILE__;  // <repo>/tools/bench/bench_coastal.cpp
  for (int i = 0; i < 2; ++i) src = src.substr(0, src.find_last_of('/'));
  return src + "/sim/worlds/maps";
}

template <class F>
Stats Timed(int queries, F f, Stats* cpu) {
  std::vector<double> wall_ms, cpu_ms;
  for (int q = 0; q < queries; ++q) {
    DualTimer t;
    t.Begin();
    f();
    cpu_ms.push_back(t.CpuUs() * 1e-3);
    wall_ms.push_back(t.WallUs() * 1e-3);
  }
  *cpu = Summarise(cpu_ms);
  return Summarise(wall_ms);
}

void Print(const char* label, const Stats& cpu, const Stats& wall, const pl::PlanResult& r,
           const pl::CoastalPlanner& cp, double res_m) {
  std::printf("  %-18s cpu median %7.3f ms (min %7.3f max %7.3f)  wall median %7.3f ms", label,
              cpu.median, cpu.min, cpu.max, wall.median);
  if (!r.ok()) {
    std::printf("  %s\n", pl::ToString(r.status));
    return;
  }
  std::printf("  expanded %7zu  path %.3f m  peak sd %.1f mm  [%s]\n", r.expanded,
              r.length_cells() * res_m, cp.PeakSd_m(r.cells) * 1e3, pl::ToString(r.method));
}

int BenchCoastal(int argc, char** argv) {
  std::string dir = WorldsDir();
  int queries = kQueries;
  for (int i = 0; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--maps") && i + 1 < argc) {
      dir = argv[++i];
    } else if (!std::strcmp(argv[i], "--queries") && i + 1 < argc) {
      queries = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr,
                   "usage: khep-bench coastal [--maps DIR] [--queries N]\n"
                   "  coastal planning (ours, not a WORKLOADS.md workload) on iar2016,\n"
                   "  widebox and box (DIR/NAME.yaml; default tools/sim/worlds/maps)\n");
      return 2;
    }
  }
  std::printf("coastal (ours): layer 20 mm x 16 headings; A* vs coastal (16 buckets), %d queries\n",
              queries);
  for (const char* name : {"iar2016", "widebox", "box"}) {
    const mapping::MapImage img = mapping::LoadMapYaml(dir + "/" + name + ".yaml");
    const mapping::CellMap cells = mapping::ToCellMap(img);
    const loc::LocaliserConfig lc;
    const mapping::IrResponse curve(lc.ir_curve);
    DualTimer t;
    t.Begin();
    const loc::BeamMap beams(cells, lc.beam_map, &curve);
    const double table_ms = t.CpuUs() * 1e-3;
    const loc::IrBeamModel model(&beams, curve, lc.ir);
    t.Begin();
    const loc::Localisability layer(beams, model);
    const double layer_ms = t.CpuUs() * 1e-3;
    pl::CostmapOptions co;
    co.inflation_margin_m = 0.02;  // the route costmap's (control/route.hpp)
    const pl::CostGrid grid = pl::BuildCostmap(img, co);
    pl::CoastalParams cp_params;
    cp_params.enabled = true;
    pl::CoastalPlanner cp;
    cp.SetLayer(grid, pl::SightLayerOf(layer, loc::Localisability::kUnconstrained), cp_params);
    auto cell_at = [&](double fx, double fy) {
      const pl::Point2 p{img.origin_x_m + fx * img.width * img.resolution_m,
                         img.origin_y_m + fy * img.height * img.resolution_m};
      const auto c = grid.WorldToCell(p);
      return c ? pl::NearestFreeCell(grid, *c, 40) : std::nullopt;
    };
    const auto a = cell_at(0.15, 0.15), b = cell_at(0.85, 0.85);
    std::printf("%s: %d x %d cells at %.0f mm; ray table %.1f ms, layer %d x %d: %.1f ms cpu\n",
                name, grid.width(), grid.height(), grid.resolution_m() * 1e3, table_ms,
                layer.width(), layer.height(), layer_ms);
    if (!a || !b) {
      std::printf("  no free query cells\n");
      continue;
    }
    pl::AStar astar;
    pl::PlanResult r;
    Stats cpu;
    Stats wall = Timed(
        queries, [&] { r = astar.Plan(grid, *a, *b); }, &cpu);
    Print("A*", cpu, wall, r, cp, grid.resolution_m());
    for (double budget : {0.025, 0.04}) {
      wall = Timed(
          queries, [&] { r = cp.Plan(grid, *a, *b, budget); }, &cpu);
      char label[32];
      std::snprintf(label, sizeof(label), "coastal %.0f mm", budget * 1e3);
      Print(label, cpu, wall, r, cp, grid.resolution_m());
    }
  }
  return 0;
}

KHEP_BENCH("coastal", "ours: coastal planning on iar2016 / widebox / box (not a WORKLOADS one)",
           BenchCoastal);

}  // namespace
}  // namespace khep::bench
