// Costmap: exact distance transform, inflation radius (blocked within, free
// beyond), wall cost, unknown cells, conservative downsampling, frames, and
// a map file through the mapping module's reader.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "khep/mapping/map_io.hpp"
#include "khep/planning/costmap.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::planning;
using khep::mapping::MapImage;

MapImage EmptyMap(int w, int h, double res, uint8_t fill = 0) {
  MapImage m;
  m.width = w;
  m.height = h;
  m.resolution_m = res;
  m.cells.assign(static_cast<size_t>(w) * h, fill);
  return m;
}

void Set(MapImage& m, int x, int y, uint8_t v) { m.cells[y * m.width + x] = v; }

CostmapOptions NoWallCost(double radius_m, double margin_m) {
  CostmapOptions o;
  o.robot_radius_m = radius_m;
  o.inflation_margin_m = margin_m;
  o.wall_cost_max = 0;
  return o;
}

// The transform equals brute force on random seed patterns, including
// images with no seed and long thin ones.
void test_edt_matches_brute_force(void** state) {
  (void)state;
  std::mt19937 rng(1);
  const int sizes[][2] = {{1, 1}, {1, 17}, {23, 1}, {16, 16}, {31, 7}, {40, 33}};
  for (auto [w, h] : sizes) {
    for (double p : {0.0, 0.01, 0.1, 0.5}) {
      std::vector<uint8_t> seeds(static_cast<size_t>(w) * h);
      std::uniform_real_distribution<double> u(0, 1);
      for (auto& s : seeds) s = u(rng) < p;
      const std::vector<double> d = SquaredDistanceTransform(seeds, w, h);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          double best = kEdtInfinity;
          for (int v = 0; v < h; ++v) {
            for (int q = 0; q < w; ++q) {
              if (seeds[v * w + q])
                best = std::min(best, double((x - q) * (x - q) + (y - v) * (y - v)));
            }
          }
          if (d[y * w + x] != best) {
            fail_msg("%dx%d p=%.2f at (%d,%d): %g, brute force %g", w, h, p, x, y, d[y * w + x],
                     best);
          }
        }
      }
    }
  }
}

// One obstacle cell: every cell whose centre is within radius + margin of
// it is kInflated, every cell beyond is traversable (35 mm robot, 5 mm
// cells, margins on and off the cell lattice).
void test_inflation_radius(void** state) {
  (void)state;
  for (double margin_m : {0.0, 0.005, 0.0125}) {
    MapImage m = EmptyMap(41, 41, 0.005);
    Set(m, 20, 20, 100);
    const CostmapOptions o = NoWallCost(0.035, margin_m);
    const CostGrid g = BuildCostmap(m, o);
    assert_int_equal(g.width(), 41);
    assert_int_equal(g.at(20, 20), kLethal);
    const double r_cells = (0.035 + margin_m) / 0.005;
    int inflated = 0;
    for (int y = 0; y < 41; ++y) {
      for (int x = 0; x < 41; ++x) {
        if (x == 20 && y == 20) continue;
        const double d = std::hypot(x - 20, y - 20);
        const bool within = d <= r_cells + 1e-9;
        if (within != (g.at(x, y) == kInflated)) {
          fail_msg("margin %.4f: (%d,%d) at %.3f cells, value %d", margin_m, x, y, d, g.at(x, y));
        }
        if (!within) assert_true(g.at(x, y) < kInflated);
        inflated += within;
      }
    }
    // Exactly the lattice points of the disc, e.g. 148 for radius 7.
    if (margin_m == 0.0) assert_int_equal(inflated, 148);
  }
}

// The wall cost is highest just outside the inflation, decays with
// distance and is 0 beyond the range; 0 everywhere when disabled.
void test_wall_cost(void** state) {
  (void)state;
  MapImage m = EmptyMap(80, 5, 0.005);
  for (int y = 0; y < 5; ++y) Set(m, 0, y, 100);
  CostmapOptions o;
  o.robot_radius_m = 0.035;
  o.inflation_margin_m = 0.0;
  o.wall_cost_max = 2.0;
  o.wall_cost_decay_m = 0.02;
  o.wall_cost_range_m = 0.08;
  const CostGrid g = BuildCostmap(m, o);
  assert_int_equal(g.at(7, 2), kInflated);  // 7 cells = 35 mm
  const int first = g.at(8, 2);
  assert_true(first > 0 && first <= 32);  // 2.0 * 16 at the edge, decayed by one cell
  assert_int_equal(first, static_cast<int>(std::lround(32 * std::exp(-0.005 / 0.02))));
  for (int x = 9; x < 80; ++x) assert_true(g.at(x, 2) <= g.at(x - 1, 2));
  assert_true(g.at(8 + 15, 2) > 0);      // 80 mm beyond the inflation: still costed
  assert_int_equal(g.at(8 + 17, 2), 0);  // beyond the range
  assert_true(g.costly_cells() > 0);
  o.wall_cost_max = 0;
  const CostGrid flat = BuildCostmap(m, o);
  assert_int_equal(flat.costly_cells(), 0);
  assert_int_equal(flat.at(8, 2), 0);
}

void test_unknown_cells(void** state) {
  (void)state;
  MapImage m = EmptyMap(30, 30, 0.01);
  for (int y = 0; y < 30; ++y) Set(m, 15, y, khep::mapping::kMapUnknown);
  CostmapOptions o = NoWallCost(0.02, 0);
  o.unknown = UnknownCells::kFree;
  o.unknown_cost = 40;
  CostGrid g = BuildCostmap(m, o);
  assert_int_equal(g.at(15, 10), 40);
  assert_int_equal(g.at(14, 10), 0);
  o.unknown = UnknownCells::kBlocked;
  g = BuildCostmap(m, o);
  assert_int_equal(g.at(15, 10), kLethal);
  assert_int_equal(g.at(14, 10), 0);  // not inflated
  o.unknown = UnknownCells::kObstacle;
  g = BuildCostmap(m, o);
  assert_int_equal(g.at(15, 10), kLethal);
  assert_int_equal(g.at(13, 10), kInflated);  // 2 cells = 20 mm
  assert_int_equal(g.at(12, 10), 0);
  // Scale-mode values: >= occupied_value is an obstacle.
  MapImage s = EmptyMap(5, 5, 0.01);
  Set(s, 1, 1, 64);
  Set(s, 3, 3, 65);
  g = BuildCostmap(s, NoWallCost(0, 0));
  assert_int_equal(g.at(1, 1), 0);
  assert_int_equal(g.at(3, 3), kLethal);
}

// Coarser planning cells: any occupied map cell makes every planning cell it
// overlaps lethal, for integer and non-integer ratios, so no obstacle is
// lost; free-only planning cells stay free.
void test_downsampling_keeps_obstacles(void** state) {
  (void)state;
  std::mt19937 rng(8);
  for (double plan_res : {0.01, 0.02, 0.03, 0.025, 0.047}) {
    MapImage m = EmptyMap(97, 61, 0.01);
    std::uniform_real_distribution<double> u(0, 1);
    for (auto& c : m.cells) c = u(rng) < 0.02 ? 100 : 0;
    CostmapOptions o = NoWallCost(0, 0);
    o.resolution_m = plan_res;
    const CostGrid g = BuildCostmap(m, o);
    assert_true(g.width() > 0);
    assert_true(g.width() * plan_res >= 97 * 0.01 - 1e-9);
    assert_true(g.height() * plan_res >= 61 * 0.01 - 1e-9);
    std::vector<bool> should(static_cast<size_t>(g.width()) * g.height(), false);
    for (int y = 0; y < m.height; ++y) {
      for (int x = 0; x < m.width; ++x) {
        if (m.cells[y * m.width + x] != 100) continue;
        // The map cell's square, in planning cells, shrunk by a hair so a
        // shared edge is not an overlap.
        const double x0 = x * 0.01 / plan_res + 1e-7, x1 = (x + 1) * 0.01 / plan_res - 1e-7;
        const double y0 = y * 0.01 / plan_res + 1e-7, y1 = (y + 1) * 0.01 / plan_res - 1e-7;
        for (int py = int(std::floor(y0)); py <= int(std::floor(y1)); ++py) {
          for (int px = int(std::floor(x0)); px <= int(std::floor(x1)); ++px) {
            should[py * g.width() + px] = true;
          }
        }
      }
    }
    for (int y = 0; y < g.height(); ++y) {
      for (int x = 0; x < g.width(); ++x) {
        const bool lethal = g.at(x, y) == kLethal;
        if (lethal != should[y * g.width() + x]) {
          fail_msg("res %.3f: planning cell (%d,%d) lethal=%d, expected %d", plan_res, x, y, lethal,
                   !lethal);
        }
      }
    }
  }
  // A planning cell finer than the map is refused.
  CostmapOptions fine = NoWallCost(0, 0);
  fine.resolution_m = 0.005;
  assert_int_equal(BuildCostmap(EmptyMap(10, 10, 0.01), fine).width(), 0);
}

void test_frames_and_nearest_free(void** state) {
  (void)state;
  CostGrid g(20, 10, 0.05, 0, 1.0, -2.0, 0.0);
  const auto c = g.WorldToCell({1.0 + 0.05 * 3.5, -2.0 + 0.05 * 7.2});
  assert_true(c.has_value());
  assert_int_equal(c->x, 3);
  assert_int_equal(c->y, 7);
  const Point2 p = g.CellToWorld({3, 7});
  assert_true(std::fabs(p.x_m - 1.175) < 1e-12 && std::fabs(p.y_m - (-2.0 + 0.375)) < 1e-12);
  assert_false(g.WorldToCell({0.99, -1.9}).has_value());
  assert_false(g.WorldToCell({1.0 + 20 * 0.05 + 1e-9, -1.9}).has_value());
  // A rotated grid: 90 degrees, grid x along map y.
  CostGrid r(10, 10, 0.1, 0, 0.0, 0.0, std::acos(-1.0) / 2);
  const Point2 q = r.CellToWorld({2, 0});
  assert_true(std::fabs(q.x_m - (-0.05)) < 1e-12 && std::fabs(q.y_m - 0.25) < 1e-12);
  const auto back = r.WorldToCell(q);
  assert_true(back && back->x == 2 && back->y == 0);
  // Snapping out of an obstacle.
  for (int x = 0; x < 5; ++x) g.set(x, 5, kInflated);
  const auto n = NearestFreeCell(g, {2, 5}, 3);
  assert_true(n.has_value());
  assert_int_equal(std::abs(n->y - 5), 1);
  assert_int_equal(n->x, 2);
  assert_false(NearestFreeCell(g, {2, 5}, 0).has_value());
  // The bitsets follow set().
  assert_true(g.Blocked({2, 5}));
  g.set(2, 5, 10);
  assert_false(g.Blocked({2, 5}));
  assert_int_equal(g.costly_cells(), 1);
  const int px = 3, py = 6;  // padded (2, 5)
  assert_true((g.row_bits()[py * g.row_words() + px / 64] >> (px & 63)) & 1);
  assert_true((g.col_bits()[px * g.col_words() + py / 64] >> (py & 63)) & 1);
}

// The jump search's bitsets kept up by set() one cell at a time equal the
// bulk rebuild of Assign(), and mean what costmap.hpp says.
void test_bitsets_incremental_equals_bulk(void** state) {
  (void)state;
  std::mt19937 rng(21);
  for (int n = 0; n < 20; ++n) {
    const int w = 1 + static_cast<int>(rng() % 140), h = 1 + static_cast<int>(rng() % 90);
    CostGrid inc(w, h, 0.01);
    std::vector<uint8_t> values(static_cast<size_t>(w) * h, 0);
    for (int k = 0; k < 3 * w * h; ++k) {  // sets, clears and overwrites
      const int x = static_cast<int>(rng() % w), y = static_cast<int>(rng() % h);
      const uint8_t v = rng() % 3 == 0   ? kLethal
                        : rng() % 5 == 0 ? kInflated
                                         : static_cast<uint8_t>(rng() % 40);
      inc.set(x, y, v);
      values[y * w + x] = v;
    }
    CostGrid bulk(w, h, 0.01);
    bulk.Assign(values);
    assert_int_equal(inc.costly_cells(), bulk.costly_cells());
    assert_int_equal(inc.passable_cells(), bulk.passable_cells());
    assert_int_equal(inc.jump_stops(), bulk.jump_stops());
    assert_int_equal(inc.blocked_cells(), bulk.blocked_cells());
    assert_int_equal(inc.isolated_blocked_cells(), bulk.isolated_blocked_cells());
    {
      size_t blocked = 0, isolated = 0;
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          if (!bulk.Blocked({x, y})) continue;
          ++blocked;
          bool alone = true;
          for (const Cell nb : {Cell{x + 1, y}, Cell{x - 1, y}, Cell{x, y + 1}, Cell{x, y - 1}}) {
            alone = alone && !(bulk.Contains(nb) && bulk.Blocked(nb));
          }
          isolated += alone;
        }
      }
      assert_int_equal(bulk.blocked_cells(), blocked);
      assert_int_equal(bulk.isolated_blocked_cells(), isolated);
    }
    for (size_t i = 0; i < (inc.padded_size() + 63) / 64 + 1; ++i) {
      assert_int_equal(inc.flat_bits()[i], bulk.flat_bits()[i]);
    }
    {  // the counts and the flat bitset mean what costmap.hpp says
      size_t passable = 0, stops = 0;
      for (int py = 0; py < h + 2; ++py) {
        for (int px = 0; px < w + 2; ++px) {
          const bool p = bulk.at(px - 1, py - 1) < kInflated;
          const size_t i = static_cast<size_t>(py) * (w + 2) + px;
          assert_int_equal((bulk.flat_bits()[i / 64] >> (i & 63)) & 1, p);
          if (px >= 1 && py >= 1 && px <= w && py <= h) {
            unsigned want = 0;
            for (int k = 0, b = 0; k < 9; ++k) {
              if (k == 4) continue;
              want |=
                  static_cast<unsigned>(bulk.at(px - 1 + k % 3 - 1, py - 1 + k / 3 - 1) < kInflated)
                  << b++;
            }
            assert_int_equal(bulk.neighbour_masks()[i] & 0xff, want);
            assert_int_equal(inc.neighbour_masks()[i] & 0xff, want);
          }
          if (!p) continue;
          ++passable;
          for (int hd = 0; hd < 4; ++hd) {
            const bool row = hd < 2;
            const size_t words = row ? bulk.row_words() : bulk.col_words();
            const int line = row ? py : px, pos = row ? px : py;
            const uint64_t* bits = bulk.stop_bits(static_cast<CostGrid::Heading>(hd));
            stops += (bits[line * words + pos / 64] >> (pos & 63)) & 1;
          }
        }
      }
      assert_int_equal(bulk.passable_cells(), passable);
      assert_int_equal(bulk.jump_stops(), stops);
    }
    const size_t row_n = static_cast<size_t>(inc.row_words()) * (h + 2);
    const size_t col_n = static_cast<size_t>(inc.col_words()) * (w + 2);
    for (size_t i = 0; i < row_n; ++i) {
      assert_int_equal(inc.row_bits()[i], bulk.row_bits()[i]);
      assert_int_equal(inc.stop_bits(CostGrid::kEast)[i], bulk.stop_bits(CostGrid::kEast)[i]);
      assert_int_equal(inc.stop_bits(CostGrid::kWest)[i], bulk.stop_bits(CostGrid::kWest)[i]);
    }
    for (size_t i = 0; i < col_n; ++i) {
      assert_int_equal(inc.col_bits()[i], bulk.col_bits()[i]);
      assert_int_equal(inc.stop_bits(CostGrid::kNorth)[i], bulk.stop_bits(CostGrid::kNorth)[i]);
      assert_int_equal(inc.stop_bits(CostGrid::kSouth)[i], bulk.stop_bits(CostGrid::kSouth)[i]);
    }
    // The meaning, cell by cell, for an interior row: east stop bit of
    // padded (px, py) = blocked, or a side free with the cell behind it blocked.
    auto free = [&](int px, int py) { return bulk.at(px - 1, py - 1) < kInflated; };
    for (int py = 1; py <= h; ++py) {
      for (int px = 0; px <= w + 1; ++px) {
        bool want = !free(px, py);
        for (int s = -1; s <= 1; s += 2) want = want || (free(px, py + s) && !free(px - 1, py + s));
        const uint64_t* line =
            bulk.stop_bits(CostGrid::kEast) + static_cast<size_t>(py) * bulk.row_words();
        assert_int_equal((line[px / 64] >> (px & 63)) & 1, want);
      }
    }
  }
}

// costmap.hpp's dead-end bits, from their definition: the canonical moves
// of a cell entered by (dx, dy) are its natural and forced neighbours
// (diagonal arrival: the two straights and the diagonal; straight arrival:
// straight on, plus the side and the side diagonal where the cell behind
// the side is blocked and the side is free), restricted to free cells and to
// diagonals with both side cells free. A cell is a dead end within d
// generations when it has no such move, or every one leads to a cell that
// is a dead end within d - 1.
struct DeadEndSpec {
  const CostGrid& g;
  bool Free(int x, int y) const { return g.Contains({x, y}) && !g.Blocked({x, y}); }
  bool Dead(int x, int y, int dx, int dy, int depth) const {
    std::vector<std::pair<int, int>> want;
    if (dx != 0 && dy != 0) {
      want = {{dx, 0}, {0, dy}, {dx, dy}};
    } else if (dx != 0) {
      want = {{dx, 0}};
      for (int s = -1; s <= 1; s += 2) {
        if (!Free(x - dx, y + s) && Free(x, y + s)) want.insert(want.end(), {{0, s}, {dx, s}});
      }
    } else {
      want = {{0, dy}};
      for (int s = -1; s <= 1; s += 2) {
        if (!Free(x + s, y - dy) && Free(x + s, y)) want.insert(want.end(), {{s, 0}, {s, dy}});
      }
    }
    for (const auto& [mx, my] : want) {
      if (!Free(x + mx, y + my)) continue;
      if (mx != 0 && my != 0 && !(Free(x + mx, y) && Free(x, y + my))) continue;
      if (depth <= 1 || !Dead(x + mx, y + my, mx, my, depth - 1)) return false;
    }
    return true;
  }
  // The high byte costmap.hpp describes, for cell (x, y), at a depth.
  unsigned Bits(int x, int y, int depth) const {
    unsigned bits = 0;
    for (int k = 0, b = 0; k < 9; ++k) {
      if (k == 4) continue;
      const int dx = k % 3 - 1, dy = k / 3 - 1;
      if (Free(x + dx, y + dy) && Dead(x + dx, y + dy, dx, dy, depth)) bits |= 1u << b;
      ++b;
    }
    return bits;
  }
};

// Construction and Assign() give every level of the dead-end bits; after
// set() they are the first level's, until Assign().
void test_dead_end_bits(void** state) {
  (void)state;
  std::mt19937 rng(5);
  int dead_seen = 0, deep_seen = 0;
  for (int n = 0; n < 8; ++n) {
    const int w = 2 + static_cast<int>(rng() % 50), h = 2 + static_cast<int>(rng() % 40);
    const double p = 0.1 + 0.05 * n;
    std::vector<uint8_t> values(static_cast<size_t>(w) * h, 0);
    CostGrid inc(w, h, 0.01);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (rng() % 1000 < p * 1000) {
          values[y * w + x] = kLethal;
          inc.set(x, y, kLethal);
        }
      }
    }
    CostGrid bulk(w, h, 0.01);
    bulk.Assign(values);
    const DeadEndSpec spec{bulk};
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(bulk.Index(x, y));
        const unsigned want = spec.Bits(x, y, CostGrid::kDeadEndDepth);
        const unsigned first = spec.Bits(x, y, 1);
        assert_int_equal(bulk.neighbour_masks()[i] >> 8, want);
        if ((inc.neighbour_masks()[i] >> 8) != first) {
          fail_msg("grid %d cell (%d,%d): after set() %#x, first level %#x", n, x, y,
                   inc.neighbour_masks()[i] >> 8, first);
        }
        dead_seen += __builtin_popcount(want);
        deep_seen += __builtin_popcount(want & ~first);
      }
    }
    inc.Assign(values);
    for (size_t i = 0; i < inc.padded_size(); ++i) {
      assert_int_equal(inc.neighbour_masks()[i], bulk.neighbour_masks()[i]);
    }
  }
  // The grids do have dead ends, and some beyond the first level.
  assert_true(dead_seen > 100);
  assert_true(deep_seen > 10);
}

// A map written by the mapping module and read back through LoadMapYaml
// gives the costmap of the in-memory map.
void test_from_map_file(void** state) {
  (void)state;
  MapImage m = EmptyMap(40, 30, 0.01);
  m.origin_x_m = -0.2;
  m.origin_y_m = 0.1;
  for (int x = 5; x < 35; ++x) Set(m, x, 12, 100);
  Set(m, 0, 0, khep::mapping::kMapUnknown);
  char dir[] = "/tmp/khep-planning-XXXXXX";
  assert_non_null(mkdtemp(dir));
  const std::string yaml = std::string(dir) + "/map.yaml";
  khep::mapping::SaveMapYaml(yaml, m);
  const MapImage loaded = khep::mapping::LoadMapYaml(yaml);
  CostmapOptions o;
  o.unknown = UnknownCells::kBlocked;
  const CostGrid a = BuildCostmap(m, o), b = BuildCostmap(loaded, o);
  assert_int_equal(a.width(), b.width());
  assert_int_equal(a.height(), b.height());
  for (int y = 0; y < a.height(); ++y) {
    for (int x = 0; x < a.width(); ++x) assert_int_equal(a.at(x, y), b.at(x, y));
  }
  assert_int_equal(b.at(0, 0), kLethal);
  assert_int_equal(b.at(20, 12), kLethal);
  assert_int_equal(b.at(20, 12 + 4), kInflated);  // 40 mm = 35 mm + 5 mm margin
  assert_true(b.at(20, 12 + 5) < kInflated);
  assert_true(std::fabs(b.origin_x_m() + 0.2) < 1e-12);
  std::remove(yaml.c_str());
  std::remove((std::string(dir) + "/map.pgm").c_str());
  rmdir(dir);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_edt_matches_brute_force),
      cmocka_unit_test(test_inflation_radius),
      cmocka_unit_test(test_wall_cost),
      cmocka_unit_test(test_unknown_cells),
      cmocka_unit_test(test_downsampling_keeps_obstacles),
      cmocka_unit_test(test_frames_and_nearest_free),
      cmocka_unit_test(test_bitsets_incremental_equals_bulk),
      cmocka_unit_test(test_dead_end_bits),
      cmocka_unit_test(test_from_map_file),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
