// W-ASTAR (../shared/bench/WORKLOADS.md): grid planning on 1000 x 1000 maps.
// Start = the lower-left cell (world (0.025, 0.025)), goal = the upper-right
// cell (world (49.975, 49.975)); 8-connected, no corner cutting, octile move
// costs, no inflation (the maps are already C-space), heuristic weight 1.
// 20 timed queries per map, reusing one planner (as a daemon would).
//
// Printed per map: the map's one-off preparation, timed apart from the
// queries (costmap build, and inside it the planner's bitsets and neighbour
// masks: CostGrid::Assign); the jump-stop density the planner chooses its
// search by (astar.hpp); a Dijkstra reference cost; then every search at
// weight 1, each checked to cost exactly the Dijkstra optimum (exit status 1
// if not), and the same at weight 10 (the 2016 system's setting, not part
// of the workload) with its path excess. The "W-ASTAR" line is the
// workload's figure: the automatic choice at weight 1. Times are per query:
// this thread's CPU time (CLOCK_THREAD_CPUTIME_ID) and wall time; on a
// shared machine quote both.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/planning/astar.hpp"
#include "khep/planning/costmap.hpp"
#include "khep/planning/smooth.hpp"

namespace khep::bench {
namespace {

namespace pl = khep::planning;

constexpr int kQueries = 20;

bool FileExists(const std::string& p) {
  if (FILE* f = std::fopen(p.c_str(), "rb")) {
    std::fclose(f);
    return true;
  }
  return false;
}

// --maps DIR, else ../shared/bench relative to the working directory (the
// repository root), else relative to this source file's repository.
std::string MapsDir(const std::string& arg) {
  if (!arg.empty()) return arg;
  if (FileExists("../shared/bench/astar-open.yaml")) return "../shared/bench";
  std::string src = __FILE__;  // <repo>/tools/bench/bench_astar.cpp
  for (int i = 0; i < 3; ++i) src = src.substr(0, src.find_last_of('/'));
  return src + "/../shared/bench";
}

struct Run {
  Stats wall_ms;  // wall clock per query
  Stats cpu_ms;   // this thread's CPU time per query (bench.hpp)
  pl::PlanResult last;
};

// One search configuration of the table.
struct Variant {
  const char* label;
  bool jump_points;
  pl::PrunedSearch pruned;
};
constexpr Variant kVariants[] = {
    {"A* cell by cell", false, pl::PrunedSearch::kAuto},
    {"A*+JPS", true, pl::PrunedSearch::kJumpPoints},
    {"canonical A*", true, pl::PrunedSearch::kCanonical},
    {"auto", true, pl::PrunedSearch::kAuto},
};

Run Time(pl::AStar& planner, const pl::CostGrid& grid, pl::Cell s, pl::Cell g, double weight,
         const Variant& v, int queries) {
  pl::AStarOptions opt;
  opt.heuristic_weight = weight;
  opt.jump_points = v.jump_points;
  opt.pruned = v.pruned;
  std::vector<double> wall_ms, cpu_ms;
  Run run;
  for (int q = 0; q < queries; ++q) {
    DualTimer t;
    t.Begin();
    run.last = planner.Plan(grid, s, g, opt);
    cpu_ms.push_back(t.CpuUs() * 1e-3);
    wall_ms.push_back(t.WallUs() * 1e-3);
  }
  run.wall_ms = Summarise(wall_ms);
  run.cpu_ms = Summarise(cpu_ms);
  return run;
}

void PrintRun(const char* label, const Run& r, double res_m, double optimal_m) {
  std::printf(
      "  %-22s runs %zu  cpu median %8.3f ms (min %8.3f max %8.3f)"
      "  wall median %8.3f ms (min %8.3f max %8.3f)",
      label, r.cpu_ms.runs, r.cpu_ms.median, r.cpu_ms.min, r.cpu_ms.max, r.wall_ms.median,
      r.wall_ms.min, r.wall_ms.max);
  if (!r.last.ok()) {
    std::printf("  %s\n", pl::ToString(r.last.status));
    return;
  }
  const double len_m = r.last.length_cells() * res_m;
  std::printf("  expanded %7zu  path %.4f m (%d straight + %d diagonal)", r.last.expanded, len_m,
              r.last.straight_moves, r.last.diagonal_moves);
  if (optimal_m > 0) std::printf("  %+.2f%% vs optimal", 100.0 * (len_m / optimal_m - 1));
  std::printf("  pushes %zu  [%s]\n", r.last.pushed, pl::ToString(r.last.method));
}

int BenchAstar(int argc, char** argv) {
  std::string maps_arg, only;
  int queries = kQueries;
  for (int i = 0; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--maps") && i + 1 < argc) {
      maps_arg = argv[++i];
    } else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) {
      only = argv[++i];
    } else if (!std::strcmp(argv[i], "--queries") && i + 1 < argc) {
      queries = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: khep-bench astar [--maps DIR] [--queries N] [--only open|random|maze]\n"
                   "  W-ASTAR (shared/bench/WORKLOADS.md): corner-to-corner queries on\n"
                   "  1000x1000 grids, every search at weights 1 and 10, CPU and wall\n"
                   "  medians per query. DIR holds astar-{open,random,maze}.yaml (default\n"
                   "  ../shared/bench from the repository root); N queries per row (20).\n");
      return 2;
    }
  }
  if (queries < 1) queries = 1;
  const std::string dir = MapsDir(maps_arg);
  std::printf(
      "W-ASTAR: 8-connected, no corner cutting, octile costs (straight %llu,"
      " diagonal %llu), no inflation, %d queries per map\n",
      static_cast<unsigned long long>(pl::kStraightCost),
      static_cast<unsigned long long>(pl::kDiagonalCost), queries);
  int status = 0;
  pl::AStar planner;
  for (const char* name : {"open", "random", "maze"}) {
    if (!only.empty() && only != name) continue;
    const std::string path = dir + "/astar-" + name + ".yaml";
    mapping::MapImage map;
    try {
      map = mapping::LoadMapYaml(path);
    } catch (const mapping::MapError& e) {
      std::fprintf(stderr, "khep-bench astar: %s\n", e.what());
      return 1;
    }
    pl::CostmapOptions copt;
    copt.robot_radius_m = 0;
    copt.inflation_margin_m = 0;
    copt.wall_cost_max = 0;
    DualTimer build;
    build.Begin();
    const pl::CostGrid grid = pl::BuildCostmap(map, copt);
    const double build_cpu_ms = build.CpuUs() * 1e-3, build_wall_ms = build.WallUs() * 1e-3;
    const auto s = grid.WorldToCell({0.025, 0.025});
    const auto g = grid.WorldToCell({49.975, 49.975});
    if (!s || !g) {
      std::fprintf(stderr, "khep-bench astar: %s: start or goal outside the map\n", path.c_str());
      return 1;
    }
    std::printf("astar-%s: %s, %dx%d cells at %.3f m, start (%d,%d) goal (%d,%d)\n", name,
                path.c_str(), grid.width(), grid.height(), grid.resolution_m(), s->x, s->y, g->x,
                g->y);
    {  // the planner's share of the preparation: bitsets and masks alone
      std::vector<uint8_t> values(static_cast<size_t>(grid.width()) * grid.height());
      for (int y = 0; y < grid.height(); ++y) {
        for (int x = 0; x < grid.width(); ++x) values[y * grid.width() + x] = grid.at(x, y);
      }
      pl::CostGrid copy(grid.width(), grid.height(), grid.resolution_m());
      DualTimer t;
      t.Begin();
      copy.Assign(values);
      std::printf(
          "  preparation (once per map, not in the query times): costmap build"
          " cpu %.3f ms wall %.3f ms, of which planner bitsets + neighbour masks"
          " (CostGrid::Assign) cpu %.3f ms wall %.3f ms\n",
          build_cpu_ms, build_wall_ms, t.CpuUs() * 1e-3, t.WallUs() * 1e-3);
    }
    const double density =
        grid.passable_cells() > 0
            ? static_cast<double>(grid.jump_stops()) / static_cast<double>(grid.passable_cells())
            : 0.0;
    const double clutter = grid.blocked_cells() > 0
                               ? static_cast<double>(grid.isolated_blocked_cells()) /
                                     static_cast<double>(grid.blocked_cells())
                               : 0.0;
    std::printf(
        "  jump stops per passable cell %.3f; isolated blocked cells %.3f of blocked"
        " (auto: canonical A* above %.2f, else jump points)\n",
        density, clutter, pl::kClutteredFraction);
    pl::AStarOptions dijkstra;
    dijkstra.heuristic_weight = 0;
    dijkstra.jump_points = false;
    const pl::PlanResult ref = planner.Plan(grid, *s, *g, dijkstra);
    const double opt_m = ref.ok() ? ref.length_cells() * grid.resolution_m() : 0;
    std::printf("  reference: Dijkstra (weight 0, cell by cell) cost %llu, expanded %zu\n",
                static_cast<unsigned long long>(ref.cost), ref.expanded);
    Run auto_w1, auto_w10, cell_w1;
    for (const double weight : {1.0, 10.0}) {
      for (const Variant& v : kVariants) {
        // Canonical A* needs weight 1 (at 10 Plan runs jump points anyway).
        if (weight != 1.0 && v.pruned == pl::PrunedSearch::kCanonical) continue;
        const Run run = Time(planner, grid, *s, *g, weight, v, queries);
        char label[40];
        std::snprintf(label, sizeof label, "%s w=%g", v.label, weight);
        PrintRun(label, run, grid.resolution_m(), opt_m);
        if (weight == 1.0) {
          const bool optimal = ref.ok() == run.last.ok() && ref.cost == run.last.cost;
          if (!optimal) {
            std::printf("  %s w=1: NOT OPTIMAL (cost %llu)\n", v.label,
                        static_cast<unsigned long long>(run.last.cost));
            status = 1;
          }
          if (!v.jump_points) cell_w1 = run;
        }
        if (v.jump_points && v.pruned == pl::PrunedSearch::kAuto) {
          (weight == 1.0 ? auto_w1 : auto_w10) = run;
        }
      }
    }
    if (auto_w1.last.ok()) {
      std::printf(
          "W-ASTAR astar-%s: %s, cpu median %.3f ms, wall median %.3f ms, expanded %zu,"
          " path %.4f m (optimal)\n",
          name, pl::ToString(auto_w1.last.method), auto_w1.cpu_ms.median, auto_w1.wall_ms.median,
          auto_w1.last.expanded, auto_w1.last.length_cells() * grid.resolution_m());
    }
    if (auto_w1.last.ok() && auto_w10.last.ok()) {
      std::printf(
          "  weight 10 vs 1 (auto): expanded %zu vs %zu (%.1fx fewer), path %+.2f%%,"
          " cpu median %.3f vs %.3f ms\n",
          auto_w10.last.expanded, auto_w1.last.expanded,
          auto_w10.last.expanded > 0 ? static_cast<double>(auto_w1.last.expanded) /
                                           static_cast<double>(auto_w10.last.expanded)
                                     : 0.0,
          100.0 * (auto_w10.last.length_cells() / auto_w1.last.length_cells() - 1),
          auto_w10.cpu_ms.median, auto_w1.cpu_ms.median);
    }
    if (cell_w1.last.ok()) {
      const double t0 = NowUs();
      const auto wp = pl::SmoothPath(grid, cell_w1.last.cells);
      const double t_ms = (NowUs() - t0) * 1e-3;
      std::printf("  smoothed (weight-1 cell-by-cell path): %zu waypoints, %.4f m, %.3f ms\n",
                  wp.size(), pl::PolylineLength_m(pl::ToWorld(grid, wp)), t_ms);
    }
  }
  return status;
}

KHEP_BENCH("astar", "W-ASTAR: A* on 1000x1000 open / random / maze grids", BenchAstar);

}  // namespace
}  // namespace khep::bench
