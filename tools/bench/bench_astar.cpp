// W-ASTAR (../shared/bench/WORKLOADS.md): grid planning on 1000 x 1000 maps.
// Start = the lower-left cell (world (0.025, 0.025)), goal = the upper-right
// cell (world (49.975, 49.975)); 8-connected, no corner cutting, octile move
// costs, no inflation (the maps are already C-space), heuristic weight 1.
// 20 timed queries per map, reusing one planner (as a daemon would). Also
// printed, not part of the workload: the same queries at weight 10 (the
// 2016 system's setting), and a check that the weight-1 path costs exactly
// what a Dijkstra search (weight 0) finds.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "astar.hpp"
#include "bench.hpp"
#include "costmap.hpp"
#include "map_io.hpp"
#include "smooth.hpp"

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

Run Time(pl::AStar& planner, const pl::CostGrid& grid, pl::Cell s, pl::Cell g,
         double weight, bool jump_points, int queries) {
  pl::AStarOptions opt;
  opt.heuristic_weight = weight;
  opt.jump_points = jump_points;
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
  std::printf("  %-14s runs %zu  cpu median %8.3f ms (min %8.3f max %8.3f)"
              "  wall median %8.3f ms (min %8.3f max %8.3f)",
              label, r.cpu_ms.runs, r.cpu_ms.median, r.cpu_ms.min, r.cpu_ms.max,
              r.wall_ms.median, r.wall_ms.min, r.wall_ms.max);
  if (!r.last.ok()) {
    std::printf("  %s\n", pl::ToString(r.last.status));
    return;
  }
  const double len_m = r.last.length_cells() * res_m;
  std::printf("  expanded %7zu  path %.4f m (%d straight + %d diagonal)", r.last.expanded,
              len_m, r.last.straight_moves, r.last.diagonal_moves);
  if (optimal_m > 0) std::printf("  %+.2f%% vs optimal", 100.0 * (len_m / optimal_m - 1));
  std::printf("  (%.1f M pushes)", r.last.pushed * 1e-6);
  std::printf("\n");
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
                   "  DIR holds astar-{open,random,maze}.yaml (default ../shared/bench\n"
                   "  from the repository root)\n");
      return 2;
    }
  }
  if (queries < 1) queries = 1;
  const std::string dir = MapsDir(maps_arg);
  std::printf("W-ASTAR: 8-connected, no corner cutting, octile costs (straight %llu,"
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
    const pl::CostGrid grid = pl::BuildCostmap(map, copt);
    const auto s = grid.WorldToCell({0.025, 0.025});
    const auto g = grid.WorldToCell({49.975, 49.975});
    if (!s || !g) {
      std::fprintf(stderr, "khep-bench astar: %s: start or goal outside the map\n",
                   path.c_str());
      return 1;
    }
    std::printf("astar-%s: %s, %dx%d cells at %.3f m, start (%d,%d) goal (%d,%d)\n", name,
                path.c_str(), grid.width(), grid.height(), grid.resolution_m(), s->x, s->y,
                g->x, g->y);
    pl::AStarOptions dijkstra;
    dijkstra.heuristic_weight = 0;
    dijkstra.jump_points = false;
    const pl::PlanResult ref = planner.Plan(grid, *s, *g, dijkstra);
    const double opt_m = ref.ok() ? ref.length_cells() * grid.resolution_m() : 0;
    std::printf("  reference: Dijkstra (weight 0, cell by cell) cost %llu, expanded %zu\n",
                static_cast<unsigned long long>(ref.cost), ref.expanded);
    Run w1;
    for (const bool jump : {false, true}) {
      const char* algo = jump ? "A*+JPS" : "A*";
      for (const double weight : {1.0, 10.0}) {
        const Run run = Time(planner, grid, *s, *g, weight, jump, queries);
        char label[32];
        std::snprintf(label, sizeof label, "%s w=%g", algo, weight);
        PrintRun(label, run, grid.resolution_m(), opt_m);
        if (weight == 1.0) {
          const bool optimal = ref.ok() == run.last.ok() && ref.cost == run.last.cost;
          if (!optimal) {
            std::printf("  %s w=1: NOT OPTIMAL (cost %llu)\n", algo,
                        static_cast<unsigned long long>(run.last.cost));
            status = 1;
          }
          if (!jump) w1 = run;
        }
      }
    }
    if (w1.last.ok()) {
      const double t0 = NowUs();
      const auto wp = pl::SmoothPath(grid, w1.last.cells);
      const double t_ms = (NowUs() - t0) * 1e-3;
      std::printf("            smoothed (weight-1 path): %zu waypoints, %.4f m, %.3f ms\n",
                  wp.size(), pl::PolylineLength_m(pl::ToWorld(grid, wp)), t_ms);
    }
  }
  return status;
}

KHEP_BENCH("astar", "W-ASTAR: A* on 1000x1000 open / random / maze grids", BenchAstar);

}  // namespace
}  // namespace khep::bench
