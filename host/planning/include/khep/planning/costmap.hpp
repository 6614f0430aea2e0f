// Planning costmap: the configuration space the A* planner searches.
//
// A CostGrid holds one byte per planning cell:
//   0 .. kMaxCost  traversable; the value is an extra cost per unit of move
//                  length, in 1/16ths (kCostUnitShift): a move of length L
//                  into a cell of cost c costs L * (1 + c / 16).
//   kInflated      within robot radius + margin of an obstacle: impassable.
//   kLethal        an obstacle cell itself (or unknown, when so configured).
// The grid is stored with a one-cell ring of kLethal around it, so the
// planner never tests bounds; at()/set() take unpadded coordinates.
//
// Coordinates: cell (ix, iy) covers [ix, ix+1) x [iy, iy+1) in cell units,
// its centre is at (ix + 0.5, iy + 0.5) * resolution in the grid frame, and
// the grid frame sits at (origin_x_m, origin_y_m, origin_yaw_rad) in the map
// frame, exactly as mapping::MapImage defines it (row 0 = bottom row).
//
// Building (BuildCostmap):
//  1. Downsampling to the planning resolution, conservative: a planning cell
//     is occupied when ANY map cell overlapping it is occupied, else unknown
//     when any overlapping map cell is unknown, else free.
//  2. The exact Euclidean distance transform of the obstacle cells
//     (Felzenszwalb and Huttenlocher, "Distance Transforms of Sampled
//     Functions", Theory of Computing 8(19), 2012), centre to centre.
//  3. Inflation: a cell whose centre is within inflation_radius_m() (robot
//     radius + margin) of an obstacle cell's centre becomes kInflated.
//     Centre-to-centre distance can under-state the clearance to an
//     obstacle's edge by up to half a cell (and a path between two cell
//     centres passes up to half a cell diagonal from them), so keep the
//     margin at least half a planning cell if that matters.
//  4. Wall cost beyond the inflation radius: c(d) = wall_cost_max * 16 *
//     exp(-(d - inflation) / wall_cost_decay_m) while d - inflation <=
//     wall_cost_range_m, rounded and clamped to kMaxCost; 0 further away.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "khep/mapping/map_io.hpp"
#include "khep/robot.h"

namespace khep::planning {

// Cell values of a CostGrid (see the file comment).
constexpr uint8_t kLethal = 255;
constexpr uint8_t kInflated = 254;
constexpr uint8_t kMaxCost = 253;
constexpr int kCostUnitShift = 4;  // cost c adds c / 16 of the move's length

// A planning cell, in unpadded grid coordinates.
struct Cell {
  int x = 0;
  int y = 0;
  friend bool operator==(Cell a, Cell b) { return a.x == b.x && a.y == b.y; }
  friend bool operator!=(Cell a, Cell b) { return !(a == b); }
};

// A point in the map frame, metres.
struct Point2 {
  double x_m = 0;
  double y_m = 0;
};

// The searchable grid. Value type, copyable; cheap to query, allocation only
// on construction.
class CostGrid {
 public:
  CostGrid() = default;
  // A width x height grid, every cell set to fill (kLethal ring around it).
  CostGrid(int width, int height, double resolution_m, uint8_t fill = 0, double origin_x_m = 0,
           double origin_y_m = 0, double origin_yaw_rad = 0);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_m_; }
  double origin_x_m() const { return origin_x_m_; }
  double origin_y_m() const { return origin_y_m_; }
  double origin_yaw_rad() const { return origin_yaw_rad_; }

  bool Contains(Cell c) const { return c.x >= 0 && c.y >= 0 && c.x < width_ && c.y < height_; }
  // Cell value; kLethal outside the grid (the ring makes this free of cost).
  uint8_t at(int ix, int iy) const {
    if (ix < -1 || iy < -1 || ix > width_ || iy > height_) return kLethal;
    return cells_[Index(ix, iy)];
  }
  uint8_t at(Cell c) const { return at(c.x, c.y); }
  // True for kInflated and kLethal (and outside the grid).
  bool Blocked(Cell c) const { return at(c) >= kInflated; }
  // Set an in-grid cell; out-of-grid writes are ignored. Keeps the
  // passability bitsets and the count of costly cells up to date.
  void set(int ix, int iy, uint8_t v);

  // Map frame <-> cells. WorldToCell is empty outside the grid.
  std::optional<Cell> WorldToCell(Point2 p) const;
  Point2 CellToWorld(Cell c) const;  // the cell's centre

  // Padded storage for the planner: (width+2) x (height+2), row-major, row 0
  // = the ring below the bottom row. Cell (ix, iy) is at Index(ix, iy).
  int stride() const { return width_ + 2; }
  int Index(int ix, int iy) const { return (iy + 1) * stride() + ix + 1; }
  const uint8_t* padded() const { return cells_.data(); }
  size_t padded_size() const { return cells_.size(); }

  // Passability bitsets over the padded grid, for jump point search: bit
  // (x & 63) of word x / 64 of padded row y (row_words() words per row) is 1
  // when padded cell (x, y) is below kInflated; col_bits() is the same for
  // padded columns (col_words() words per column). Ring and tail bits are 0.
  int row_words() const { return (width_ + 2 + 63) / 64; }
  int col_words() const { return (height_ + 2 + 63) / 64; }
  const uint64_t* row_bits() const { return row_bits_.data(); }
  const uint64_t* col_bits() const { return col_bits_.data(); }
  // Where a straight jump must stop, per direction, in the same layouts
  // (rows for kEast / kWest, columns for kNorth / kSouth): bit set when the
  // cell is blocked, or when a cell beside it (up or down for a row, left or
  // right for a column) is passable while the one behind that is blocked, so
  // the cell has a forced neighbour for a move in that direction. Rows 0
  // and height + 1 (columns 0 and width + 1) are all ones.
  enum Heading { kEast = 0, kWest = 1, kNorth = 2, kSouth = 3 };
  const uint64_t* stop_bits(Heading h) const { return stop_[h].data(); }
  // Passability as one flat bitset over the padded storage: bit i is 1 when
  // padded cell i (Index()) is below kInflated. One spare word at the end,
  // so 64-bit loads at any byte of the set stay inside it.
  const uint64_t* flat_bits() const { return flat_bits_.data(); }
  // Per padded cell, low byte: which of its 8 neighbours are passable, bit b
  // for the neighbour (dx, dy) with code k = (dy + 1) * 3 + dx + 1,
  // b = k - (k > 4). High byte, the same bits: that neighbour is passable
  // but a dead end when entered by that move. Canonical A* entering it would
  // expand nothing (internal/canonical_moves.hpp: no natural or forced
  // neighbour to move to), or only cells that are themselves dead ends that
  // way, to kDeadEndDepth generations: everything it would ever push lies
  // within kDeadEndDepth cells (Chebyshev) of this cell. Canonical A* does
  // not push such neighbours unless the goal is that close (astar-random:
  // 336196 -> 241148 cells expanded, same paths). Every level is computed on
  // construction and by Assign(); set() turns the bits into the first
  // level's (true, but fewer: over the whole grid at the first set(), then
  // around each change), until the next Assign(). Meaningful for in-grid
  // cells (the ring's are 0).
  static constexpr int kDeadEndDepth = 4;
  const uint16_t* neighbour_masks() const { return neighbours_.data(); }
  // Passable cells with a cost above 0. When 0, every move costs its length
  // alone and the planner may use jump point search.
  size_t costly_cells() const { return costly_cells_; }
  // Passable cells, and how many (passable cell, heading) pairs have their
  // stop bit set. jump_stops() / passable_cells() is the density of jump
  // points (0 on an open floor, 0.43 on 5-cell corridors, 1.36 on 25 %
  // random obstacles): the planner's cheap measure for choosing between
  // jump point search and canonical A* (astar.hpp).
  size_t passable_cells() const { return passable_cells_; }
  size_t jump_stops() const { return jump_stops_; }
  // In-grid blocked cells, and those of them whose in-grid 4-neighbours are
  // all passable. isolated / blocked measures clutter: 0 for walls and
  // boxes, 0.32 at 25 % random obstacles, 0.92 at 2 %. The planner chooses
  // canonical A* over jump point search on cluttered grids (astar.hpp).
  size_t blocked_cells() const { return blocked_cells_; }
  size_t isolated_blocked_cells() const { return isolated_blocked_; }

  // Replace every cell at once (width * height values, row 0 = bottom);
  // faster than set() cell by cell. Ignored if the size is wrong.
  void Assign(const std::vector<uint8_t>& values);

 private:
  int width_ = 0, height_ = 0;
  double resolution_m_ = 0;
  double origin_x_m_ = 0, origin_y_m_ = 0, origin_yaw_rad_ = 0;
  std::vector<uint8_t> cells_;
  bool P(int px, int py) const {  // padded passability, from the cells
    return cells_[static_cast<size_t>(py) * stride() + px] < kInflated;
  }
  void UpdateStopBit(int h, int px, int py);
  int StopCount(int px, int py) const;  // stop bits of a passable padded cell
  bool Isolated(int ix, int iy) const;  // blocked, no blocked 4-neighbour (in grid)
  void RebuildBits();

  void UpdateNeighbourMasks(int px, int py);
  unsigned DeadEnds(size_t i, const uint8_t* below) const;
  bool dead_ends_deep_ = false;  // neighbours_'s high bytes hold every level
  void RebuildDeadEnds();
  std::vector<uint64_t> flat_bits_;
  std::vector<uint16_t> neighbours_;
  std::vector<uint64_t> row_bits_;
  std::vector<uint64_t> col_bits_;
  std::vector<uint64_t> stop_[4];
  size_t costly_cells_ = 0;
  size_t passable_cells_ = 0;
  size_t jump_stops_ = 0;
  size_t blocked_cells_ = 0;
  size_t isolated_blocked_ = 0;
};

// What unknown map cells become.
enum class UnknownCells {
  kFree,      // traversable, with cost unknown_cost (exploration into them)
  kBlocked,   // kLethal, but not inflated (frontiers stay reachable up to them)
  kObstacle,  // treated as obstacles: kLethal and inflated
};

struct CostmapOptions {
  // Robot body radius (robot.h: KHEP_BODY_RADIUS_UM, 35 mm).
  double robot_radius_m = KHEP_BODY_RADIUS_UM * 1e-6;
  // Extra clearance added to the robot radius for inflation.
  double inflation_margin_m = 0.005;
  // Planning cell size; 0 means the map's resolution. Must be >= the map's.
  double resolution_m = 0;
  UnknownCells unknown = UnknownCells::kFree;
  uint8_t unknown_cost = 0;  // cost of an unknown cell under kFree (<= kMaxCost)
  // A map value v in 1..254 counts as occupied when v >= occupied_value
  // (map_server scale mode gives 1..99; trinary gives only 0/100/255).
  uint8_t occupied_value = 65;
  // Wall cost (file comment, step 4). wall_cost_max is the extra cost factor
  // just outside the inflation radius (2.0: a move there costs 3x its
  // length); 0 disables the wall cost.
  double wall_cost_max = 2.0;
  double wall_cost_decay_m = 0.02;
  double wall_cost_range_m = 0.08;

  double inflation_radius_m() const { return robot_radius_m + inflation_margin_m; }
};

// A read-only occupancy grid in MapImage's layout and value convention
// (0 free, 100 occupied, 255 unknown; row 0 = bottom). The cells pointer is
// borrowed for the duration of the call.
struct OccupancyView {
  int width = 0, height = 0;
  double resolution_m = 0;
  double origin_x_m = 0, origin_y_m = 0, origin_yaw_rad = 0;
  const uint8_t* cells = nullptr;  // width * height values
};

OccupancyView ViewOf(const mapping::MapImage& map);

// Build the costmap (file comment). Returns an empty grid (width 0) when the
// view is empty or the options are invalid (resolution below the map's,
// negative radii).
CostGrid BuildCostmap(const OccupancyView& map, const CostmapOptions& options);
inline CostGrid BuildCostmap(const mapping::MapImage& map, const CostmapOptions& options) {
  return BuildCostmap(ViewOf(map), options);
}

// Exact squared Euclidean distance transform, in cells squared, of a
// width x height row-major binary image: out[i] = min over seed cells j of
// |p_i - p_j|^2 (0 on seeds), or kEdtInfinity when there is no seed.
// Felzenszwalb and Huttenlocher 2012: one 1-D lower envelope of parabolas
// pass per column, then per row; O(width * height).
constexpr double kEdtInfinity = 1e20;
std::vector<double> SquaredDistanceTransform(const std::vector<uint8_t>& seeds, int width,
                                             int height);

// The nearest cell (Euclidean, ties broken by scan order) with a value
// below kInflated within max_radius_cells of c, or empty. For snapping a
// start or goal that localisation error put inside the inflation.
std::optional<Cell> NearestFreeCell(const CostGrid& grid, Cell c, int max_radius_cells);

}  // namespace khep::planning
