#include "khep/planning/costmap.hpp"

#include <algorithm>
#include <cmath>

#include "khep/planning/internal/canonical_moves.hpp"

namespace khep::planning {

CostGrid::CostGrid(int width, int height, double resolution_m, uint8_t fill, double origin_x_m,
                   double origin_y_m, double origin_yaw_rad)
    : width_(std::max(width, 0)),
      height_(std::max(height, 0)),
      resolution_m_(resolution_m),
      origin_x_m_(origin_x_m),
      origin_y_m_(origin_y_m),
      origin_yaw_rad_(origin_yaw_rad),
      cells_(static_cast<size_t>(width_ + 2) * (height_ + 2), kLethal) {
  for (int iy = 0; iy < height_; ++iy) {
    std::fill_n(cells_.begin() + Index(0, iy), width_, fill);
  }
  costly_cells_ = fill > 0 && fill < kInflated ? static_cast<size_t>(width_) * height_ : 0;
  RebuildBits();
}

void CostGrid::Assign(const std::vector<uint8_t>& values) {
  if (values.size() != static_cast<size_t>(width_) * height_) return;
  costly_cells_ = 0;
  for (int iy = 0; iy < height_; ++iy) {
    const uint8_t* src = values.data() + static_cast<size_t>(iy) * width_;
    std::copy_n(src, width_, cells_.begin() + Index(0, iy));
    for (int ix = 0; ix < width_; ++ix) costly_cells_ += src[ix] > 0 && src[ix] < kInflated;
  }
  RebuildBits();
}

// Stop bit h of padded cell (px, py), from the cells (costmap.hpp).
void CostGrid::UpdateStopBit(int h, int px, int py) {
  const bool row = h == kEast || h == kWest;
  const int line = row ? py : px, pos = row ? px : py;
  const int last = row ? height_ + 1 : width_ + 1;
  if (line <= 0 || line >= last) return;  // ring lines stay all ones
  const int back = h == kEast || h == kNorth ? -1 : 1;
  bool stop = !P(px, py);
  for (int side = -1; side <= 1 && !stop; side += 2) {
    const int sx = row ? px : px + side, sy = row ? py + side : py;
    const int bx = row ? px + back : sx, by = row ? sy : py + back;
    const bool behind_ok = bx >= 0 && by >= 0 && bx <= width_ + 1 && by <= height_ + 1 && P(bx, by);
    stop = P(sx, sy) && !behind_ok;
  }
  const int words = row ? row_words() : col_words();
  uint64_t& w = stop_[h][static_cast<size_t>(line) * words + pos / 64];
  const uint64_t bit = uint64_t{1} << (pos & 63);
  w = stop ? (w | bit) : (w & ~bit);
}

// Stop bits set for padded cell (px, py) over the four headings (0 for a
// blocked cell: jump_stops() counts passable cells only).
int CostGrid::StopCount(int px, int py) const {
  if (px < 0 || py < 0 || px > width_ + 1 || py > height_ + 1 || !P(px, py)) return 0;
  int n = 0;
  for (int h = 0; h < 4; ++h) {
    const bool row = h == kEast || h == kWest;
    const int line = row ? py : px, pos = row ? px : py;
    const int words = row ? row_words() : col_words();
    n += static_cast<int>(stop_[h][static_cast<size_t>(line) * words + pos / 64] >> (pos & 63) & 1);
  }
  return n;
}

// neighbour_masks() of the in-grid cells around padded cell (px, py): the
// passability bits within one cell, then the dead-end bits.
void CostGrid::UpdateNeighbourMasks(int px, int py) {
  for (int cy = py - 1; cy <= py + 1; ++cy) {
    for (int cx = px - 1; cx <= px + 1; ++cx) {
      if (cx < 1 || cy < 1 || cx > width_ || cy > height_) continue;
      unsigned m = 0;
      for (int k = 0, b = 0; k < 9; ++k) {
        if (k == 4) continue;
        m |= static_cast<unsigned>(P(cx + k % 3 - 1, cy + k / 3 - 1)) << b++;
      }
      uint16_t& v = neighbours_[static_cast<size_t>(cy) * stride() + cx];
      v = static_cast<uint16_t>((v & 0xff00u) | m);
    }
  }
  // Deeper levels would need a window of 2 kDeadEndDepth + 1 cells per
  // set(); instead set() keeps the first level only (exact, and a subset of
  // every level's, so the bits stay true): at the first set() after
  // construction or Assign() over the whole grid, then within two cells of
  // the change, the first level's reach. Assign() restores all levels.
  const int reach = dead_ends_deep_ ? std::max(width_, height_) : 2;
  dead_ends_deep_ = false;
  for (int cy = std::max(1, py - reach); cy <= std::min(height_, py + reach); ++cy) {
    for (int cx = std::max(1, px - reach); cx <= std::min(width_, px + reach); ++cx) {
      uint16_t& v = neighbours_[static_cast<size_t>(cy) * stride() + cx];
      v = static_cast<uint16_t>((v & 0xffu) |
                                DeadEnds(static_cast<size_t>(cy) * stride() + cx, nullptr) << 8);
    }
  }
}

// Dead-end bits of in-grid padded cell i at one level: the passable
// neighbours whose canonical moves, entered from i, all go to cells marked in
// `below` (those cells' bits one level down; nullptr at level 1: none).
unsigned CostGrid::DeadEnds(size_t i, const uint8_t* below) const {
  const uint16_t* const succ = &internal::GetCanonicalMoves().successors[0][0];
  unsigned mask = neighbours_[i] & 0xffu, dead = 0;
  while (mask != 0) {
    const int b = __builtin_ctz(mask);
    mask &= mask - 1;
    const int k = b + (b >= 4);
    const size_t j = i + static_cast<size_t>(internal::CodeDy(k) * stride() + internal::CodeDx(k));
    const unsigned moves = succ[k * 256 + (neighbours_[j] & 0xffu)];
    const unsigned ends = below != nullptr ? internal::MovesOf(below[j]) : 0;
    if ((moves & ~ends) == 0) dead |= 1u << b;
  }
  return dead;
}

// Every cell's dead-end bits (costmap.hpp), by levels: level 1 marks a
// passable neighbour whose canonical moves for that arrival are none, level
// l one whose moves all go to cells marked at level l - 1 (from that
// neighbour); each level reads the previous one of the neighbours, over the
// padded layout (the ring's entries are 0 and never read: impassable).
void CostGrid::RebuildDeadEnds() {
  const size_t n = neighbours_.size();
  const int pw = stride();
  std::vector<uint8_t> prev(n, 0), cur(n, 0);
  for (int level = 1; level <= kDeadEndDepth; ++level) {
    for (int py = 1; py <= height_; ++py) {
      const size_t row = static_cast<size_t>(py) * pw;
      for (size_t i = row + 1; i <= row + static_cast<size_t>(width_); ++i) {
        cur[i] = static_cast<uint8_t>(DeadEnds(i, level == 1 ? nullptr : prev.data()));
      }
    }
    prev.swap(cur);
  }
  for (size_t i = 0; i < n; ++i) {
    neighbours_[i] = static_cast<uint16_t>((neighbours_[i] & 0xffu) | prev[i] << 8);
  }
  dead_ends_deep_ = true;
}

bool CostGrid::Isolated(int ix, int iy) const {
  if (!Contains({ix, iy}) || at(ix, iy) < kInflated) return false;
  const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const Cell n{ix + dx[k], iy + dy[k]};
    if (Contains(n) && at(n) >= kInflated) return false;
  }
  return true;
}

void CostGrid::RebuildBits() {
  const int rw = row_words(), cw = col_words(), pw = width_ + 2, ph = height_ + 2;
  row_bits_.assign(static_cast<size_t>(rw) * ph, 0);
  col_bits_.assign(static_cast<size_t>(cw) * pw, 0);
  flat_bits_.assign((cells_.size() + 63) / 64 + 1, 0);
  passable_cells_ = 0;
  for (int py = 0; py < ph; ++py) {
    for (int px = 0; px < pw; ++px) {
      if (!P(px, py)) continue;
      ++passable_cells_;
      row_bits_[static_cast<size_t>(py) * rw + px / 64] |= uint64_t{1} << (px & 63);
      col_bits_[static_cast<size_t>(px) * cw + py / 64] |= uint64_t{1} << (py & 63);
      const size_t i = static_cast<size_t>(py) * pw + px;
      flat_bits_[i / 64] |= uint64_t{1} << (i & 63);
    }
  }
  neighbours_.assign(cells_.size(), 0);
  for (int py = 1; py <= height_; ++py) {
    const uint8_t* below = cells_.data() + static_cast<size_t>(py - 1) * pw;
    const uint8_t* here = below + pw;
    const uint8_t* above = here + pw;
    uint16_t* out = neighbours_.data() + static_cast<size_t>(py) * pw;
    for (int px = 1; px <= width_; ++px) {
      out[px] =
          static_cast<uint16_t>((below[px - 1] < kInflated) | (below[px] < kInflated) << 1 |
                                (below[px + 1] < kInflated) << 2 | (here[px - 1] < kInflated) << 3 |
                                (here[px + 1] < kInflated) << 4 | (above[px - 1] < kInflated) << 5 |
                                (above[px] < kInflated) << 6 | (above[px + 1] < kInflated) << 7);
    }
  }
  RebuildDeadEnds();
  // Word-parallel stop masks; tail bits are ones (beyond the ring anyway).
  for (int h = 0; h < 4; ++h) {
    const bool row = h == kEast || h == kWest;
    const int words = row ? rw : cw, lines = row ? ph : pw;
    const std::vector<uint64_t>& bits = row ? row_bits_ : col_bits_;
    std::vector<uint64_t>& stop = stop_[h];
    stop.assign(static_cast<size_t>(words) * lines, ~uint64_t{0});
    const bool forward = h == kEast || h == kNorth;
    for (int l = 1; l + 1 < lines; ++l) {
      const uint64_t* self = bits.data() + static_cast<size_t>(l) * words;
      const uint64_t* a = self + words;  // the lines on either side
      const uint64_t* b = self - words;
      for (int k = 0; k < words; ++k) {
        // behind(c) = side(c - 1) moving forward, side(c + 1) moving back.
        uint64_t ba, bb;
        if (forward) {
          ba = a[k] << 1 | (k > 0 ? a[k - 1] >> 63 : 0);
          bb = b[k] << 1 | (k > 0 ? b[k - 1] >> 63 : 0);
        } else {
          ba = a[k] >> 1 | (k + 1 < words ? a[k + 1] << 63 : 0);
          bb = b[k] >> 1 | (k + 1 < words ? b[k + 1] << 63 : 0);
        }
        stop[static_cast<size_t>(l) * words + k] = ~self[k] | (a[k] & ~ba) | (b[k] & ~bb);
      }
    }
  }
  blocked_cells_ = static_cast<size_t>(width_) * height_ - (passable_cells_);
  isolated_blocked_ = 0;
  for (int iy = 0; iy < height_; ++iy) {
    for (int ix = 0; ix < width_; ++ix) isolated_blocked_ += Isolated(ix, iy);
  }
  // Stop bits on passable cells: a passable bit is 0 in the ring and tails.
  jump_stops_ = 0;
  for (int h = 0; h < 4; ++h) {
    const std::vector<uint64_t>& bits = h == kEast || h == kWest ? row_bits_ : col_bits_;
    for (size_t k = 0; k < bits.size(); ++k) {
      jump_stops_ += static_cast<size_t>(__builtin_popcountll(stop_[h][k] & bits[k]));
    }
  }
}

void CostGrid::set(int ix, int iy, uint8_t v) {
  if (!Contains({ix, iy})) return;
  uint8_t& cell = cells_[Index(ix, iy)];
  costly_cells_ -= cell > 0 && cell < kInflated;
  costly_cells_ += v > 0 && v < kInflated;
  const bool was = cell < kInflated, now = v < kInflated;
  if (was == now) {
    cell = v;
    return;
  }
  const int px = ix + 1, py = iy + 1;
  // Every stop bit that reads this cell: itself, and its neighbours in the
  // lines beside it (as the side cell, or as the cell behind a side cell).
  // Their counts leave jump_stops_ before the change and re-enter after.
  for (int d = -1; d <= 1; ++d) {
    for (int e = -1; e <= 1; ++e) jump_stops_ -= static_cast<size_t>(StopCount(px + d, py + e));
  }
  const int nx[5] = {ix, ix + 1, ix - 1, ix, ix}, ny[5] = {iy, iy, iy, iy + 1, iy - 1};
  for (int k = 0; k < 5; ++k) isolated_blocked_ -= Isolated(nx[k], ny[k]);
  cell = v;
  for (int k = 0; k < 5; ++k) isolated_blocked_ += Isolated(nx[k], ny[k]);
  blocked_cells_ = now ? blocked_cells_ - 1 : blocked_cells_ + 1;
  passable_cells_ = now ? passable_cells_ + 1 : passable_cells_ - 1;
  uint64_t& rw = row_bits_[static_cast<size_t>(py) * row_words() + px / 64];
  uint64_t& cw = col_bits_[static_cast<size_t>(px) * col_words() + py / 64];
  const size_t fi = static_cast<size_t>(Index(ix, iy));
  uint64_t& fw = flat_bits_[fi / 64];
  const uint64_t rb = uint64_t{1} << (px & 63), cb = uint64_t{1} << (py & 63);
  const uint64_t fb = uint64_t{1} << (fi & 63);
  rw = now ? (rw | rb) : (rw & ~rb);
  cw = now ? (cw | cb) : (cw & ~cb);
  fw = now ? (fw | fb) : (fw & ~fb);
  UpdateNeighbourMasks(px, py);
  for (int d = -1; d <= 1; ++d) {
    for (int e = -1; e <= 1; ++e) {
      const int x = px + d, y = py + e;
      if (x < 0 || y < 0 || x > width_ + 1 || y > height_ + 1) continue;
      for (int h = 0; h < 4; ++h) UpdateStopBit(h, x, y);
    }
  }
  for (int d = -1; d <= 1; ++d) {
    for (int e = -1; e <= 1; ++e) jump_stops_ += static_cast<size_t>(StopCount(px + d, py + e));
  }
}

std::optional<Cell> CostGrid::WorldToCell(Point2 p) const {
  if (resolution_m_ <= 0) return std::nullopt;
  const double dx = p.x_m - origin_x_m_, dy = p.y_m - origin_y_m_;
  const double c = std::cos(origin_yaw_rad_), s = std::sin(origin_yaw_rad_);
  const double gx = (c * dx + s * dy) / resolution_m_;
  const double gy = (-s * dx + c * dy) / resolution_m_;
  if (!(gx >= 0 && gy >= 0 && gx < width_ && gy < height_)) return std::nullopt;
  return Cell{static_cast<int>(gx), static_cast<int>(gy)};
}

Point2 CostGrid::CellToWorld(Cell cell) const {
  const double gx = (cell.x + 0.5) * resolution_m_;
  const double gy = (cell.y + 0.5) * resolution_m_;
  const double c = std::cos(origin_yaw_rad_), s = std::sin(origin_yaw_rad_);
  return {origin_x_m_ + c * gx - s * gy, origin_y_m_ + s * gx + c * gy};
}

OccupancyView ViewOf(const mapping::MapImage& map) {
  OccupancyView v;
  v.width = map.width;
  v.height = map.height;
  v.resolution_m = map.resolution_m;
  v.origin_x_m = map.origin_x_m;
  v.origin_y_m = map.origin_y_m;
  v.origin_yaw_rad = map.origin_yaw_rad;
  v.cells =
      map.cells.size() == static_cast<size_t>(map.width) * map.height ? map.cells.data() : nullptr;
  return v;
}

namespace {

// Lower envelope of the parabolas (q - p)^2 + f[p] over the finite f[p]
// (Felzenszwalb and Huttenlocher 2012, algorithm DT(f)). Only finite samples
// enter the envelope, so "no seed" stays exactly kEdtInfinity instead of
// suffering cancellation between huge values. d may not alias f.
void DistanceTransform1d(const double* f, int n, double* d, int* v, double* z) {
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] >= kEdtInfinity) continue;
    double s = -kEdtInfinity;
    while (k >= 0) {
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s > z[k]) break;
      --k;
    }
    if (k < 0) s = -kEdtInfinity;
    ++k;
    v[k] = q;
    z[k] = s;
  }
  if (k < 0) {
    std::fill_n(d, n, kEdtInfinity);
    return;
  }
  const int last = k;
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (k < last && z[k + 1] < q) ++k;
    const double dq = double(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

// Planning-cell range [lo[i], hi[i]] overlapped by each map cell i along one
// axis, for a planning cell size of `ratio` map cells (>= 1).
void OverlapRanges(int n_map, double ratio, std::vector<int>* lo, std::vector<int>* hi) {
  lo->resize(n_map);
  hi->resize(n_map);
  const double k = std::round(ratio);
  const bool integral = std::fabs(ratio - k) < 1e-9;
  for (int i = 0; i < n_map; ++i) {
    if (integral) {
      (*lo)[i] = (*hi)[i] = i / static_cast<int>(k);
    } else {
      (*lo)[i] = static_cast<int>(std::floor(i / ratio + 1e-9));
      (*hi)[i] = static_cast<int>(std::ceil((i + 1) / ratio - 1e-9)) - 1;
    }
  }
}

enum : uint8_t { kFreeClass = 0, kUnknownClass = 1, kOccupiedClass = 2 };

}  // namespace

std::vector<double> SquaredDistanceTransform(const std::vector<uint8_t>& seeds, int width,
                                             int height) {
  const size_t n = static_cast<size_t>(width) * height;
  std::vector<double> out(n, kEdtInfinity);
  if (width <= 0 || height <= 0 || seeds.size() != n) return out;
  for (size_t i = 0; i < n; ++i) out[i] = seeds[i] ? 0.0 : kEdtInfinity;
  const int m = std::max(width, height);
  std::vector<double> f(m), d(m), z(m + 1);
  std::vector<int> v(m);
  for (int x = 0; x < width; ++x) {  // columns
    for (int y = 0; y < height; ++y) f[y] = out[static_cast<size_t>(y) * width + x];
    DistanceTransform1d(f.data(), height, d.data(), v.data(), z.data());
    for (int y = 0; y < height; ++y) out[static_cast<size_t>(y) * width + x] = d[y];
  }
  for (int y = 0; y < height; ++y) {  // rows
    double* row = out.data() + static_cast<size_t>(y) * width;
    std::copy_n(row, width, f.data());
    DistanceTransform1d(f.data(), width, row, v.data(), z.data());
  }
  return out;
}

CostGrid BuildCostmap(const OccupancyView& map, const CostmapOptions& o) {
  if (map.width <= 0 || map.height <= 0 || map.cells == nullptr || !(map.resolution_m > 0)) {
    return {};
  }
  const double res_m = o.resolution_m > 0 ? o.resolution_m : map.resolution_m;
  if (res_m < map.resolution_m * (1 - 1e-9) || o.robot_radius_m < 0 || o.inflation_margin_m < 0 ||
      o.wall_cost_max < 0 || o.wall_cost_decay_m < 0 || o.wall_cost_range_m < 0) {
    return {};
  }
  const double ratio = res_m / map.resolution_m;
  std::vector<int> xlo, xhi, ylo, yhi;
  OverlapRanges(map.width, ratio, &xlo, &xhi);
  OverlapRanges(map.height, ratio, &ylo, &yhi);
  const int w = xhi.back() + 1, h = yhi.back() + 1;

  // 1. Conservative downsampling: occupied > unknown > free.
  std::vector<uint8_t> cls(static_cast<size_t>(w) * h, kFreeClass);
  for (int my = 0; my < map.height; ++my) {
    for (int mx = 0; mx < map.width; ++mx) {
      const uint8_t v = map.cells[static_cast<size_t>(my) * map.width + mx];
      uint8_t c = kFreeClass;
      if (v == mapping::kMapUnknown) {
        c = kUnknownClass;
      } else if (v != mapping::kMapFree && v >= o.occupied_value) {
        c = kOccupiedClass;
      }
      if (c == kFreeClass) continue;
      for (int py = ylo[my]; py <= yhi[my]; ++py) {
        for (int px = xlo[mx]; px <= xhi[mx]; ++px) {
          uint8_t& dst = cls[static_cast<size_t>(py) * w + px];
          dst = std::max(dst, c);
        }
      }
    }
  }

  // 2. Distance to the nearest obstacle centre, in cells squared.
  std::vector<uint8_t> seeds(cls.size());
  for (size_t i = 0; i < cls.size(); ++i) {
    seeds[i] = cls[i] == kOccupiedClass ||
               (cls[i] == kUnknownClass && o.unknown == UnknownCells::kObstacle);
  }
  const std::vector<double> d2 = SquaredDistanceTransform(seeds, w, h);

  // 3 + 4. Inflation and wall cost.
  const double infl_cells = o.inflation_radius_m() / res_m;
  const double infl2 = infl_cells * infl_cells + 1e-6;
  const double range_cells = o.wall_cost_range_m / res_m;
  const double decay_cells = o.wall_cost_decay_m / res_m;
  const double cost0 = o.wall_cost_max * (1 << kCostUnitShift);
  std::vector<uint8_t> values(static_cast<size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      uint8_t v = 0;
      if (cls[i] == kOccupiedClass ||
          (cls[i] == kUnknownClass && o.unknown != UnknownCells::kFree)) {
        v = kLethal;
      } else if (d2[i] <= infl2) {
        v = kInflated;
      } else {
        if (cls[i] == kUnknownClass) v = std::min(o.unknown_cost, kMaxCost);
        const double beyond = std::sqrt(d2[i]) - infl_cells;
        if (cost0 > 0 && beyond <= range_cells + 1e-9) {
          const double c = decay_cells > 0 ? cost0 * std::exp(-beyond / decay_cells) : cost0;
          const double cr = std::min<double>(std::round(c), kMaxCost);
          v = std::max<uint8_t>(v, static_cast<uint8_t>(cr));
        }
      }
      values[i] = v;
    }
  }
  CostGrid grid(w, h, res_m, 0, map.origin_x_m, map.origin_y_m, map.origin_yaw_rad);
  grid.Assign(values);
  return grid;
}

std::optional<Cell> NearestFreeCell(const CostGrid& grid, Cell c, int max_radius_cells) {
  std::optional<Cell> best;
  long best_d2 = static_cast<long>(max_radius_cells) * max_radius_cells + 1;
  for (int dy = -max_radius_cells; dy <= max_radius_cells; ++dy) {
    for (int dx = -max_radius_cells; dx <= max_radius_cells; ++dx) {
      const long d2 = static_cast<long>(dx) * dx + static_cast<long>(dy) * dy;
      const Cell n{c.x + dx, c.y + dy};
      if (d2 < best_d2 && grid.Contains(n) && !grid.Blocked(n)) {
        best_d2 = d2;
        best = n;
      }
    }
  }
  return best;
}

}  // namespace khep::planning
