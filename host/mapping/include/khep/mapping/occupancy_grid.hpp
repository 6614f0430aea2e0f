// A sparse, tiled, unbounded occupancy grid with int16 log-odds cells.
//
// Cells are addressed by signed int32 indices (ix, iy) in every direction; a
// 64 x 64 tile is allocated the first time one of its cells is written, so an
// arena of any shape and extent costs memory only where the robot has been.
// Cell (ix, iy) covers [origin + ix*res, origin + (ix+1)*res) in x (same in y),
// with the origin fixed at construction (micrometres, map frame).
//
// Values are log-odds l = log(p / (1 - p)) in units of 1/kLogOddsPerNat nats,
// clamped to [l_min, l_max]; a cell never observed holds kLogOddsUnknown.
// Every update is one load from a 65536-entry table indexed by the cell's
// current value (Cartographer keeps its probability grids the same way), so
// the hot path has no branch, no clamp and no arithmetic.
//
// Tiles are shared copy-on-write: copying a grid copies tile pointers only and
// the first write to a shared tile clones it (for per-particle maps in SLAM).
// Not thread-safe: one writer, and no reader while it writes.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "khep/mapping/map_io.hpp"

namespace khep::mapping {

// Log-odds scale: 1024 units per nat, so the clamp range of a few nats uses
// about 12 of the 16 bits and one unit is 0.1 % in odds.
constexpr int kLogOddsPerNat = 1024;
// Never observed (log-odds tables map it as if it held 0, p = 0.5).
constexpr int16_t kLogOddsUnknown = INT16_MIN;

// Sensor-model probabilities and clamping bounds. Defaults are OctoMap's
// (Hornung et al., Autonomous Robots 2013): hit 0.7, miss 0.4, clamp
// 0.12..0.97, so a cell can change its mind after a few readings.
struct LogOddsParams {
  double p_hit = 0.7;   // p(occupied | the sensor reported an obstacle here)
  double p_miss = 0.4;  // p(occupied | the sensor saw through this cell)
  double p_min = 0.12;  // clamp
  double p_max = 0.97;  // clamp
};

// Log-odds <-> probability (for files, viz and tests).
int16_t LogOddsFromProbability(double p);  // rounded, saturating
double ProbabilityFromLogOdds(int16_t l);  // kLogOddsUnknown -> 0.5

// An update table: new = table[uint16(old)], which adds a log-odds delta and
// clamps to [l_min, l_max]; kLogOddsUnknown is treated as 0. Copies share
// the 128 KiB of entries (they never change), so copying a grid, as SLAM
// does for every particle it resamples, does not copy its tables.
class UpdateTable {
 public:
  UpdateTable() = default;
  UpdateTable(int delta, int16_t l_min, int16_t l_max);
  int16_t operator()(int16_t old) const { return entries_[static_cast<uint16_t>(old)]; }

 private:
  std::shared_ptr<const std::vector<int16_t>> table_;
  const int16_t* entries_ = nullptr;  // table_'s data
};

struct CellIndex {
  int32_t x = 0;
  int32_t y = 0;
  bool operator==(const CellIndex& o) const { return x == o.x && y == o.y; }
};

// Inclusive cell range; empty when min > max.
struct CellBounds {
  int32_t min_x = 0, min_y = 0, max_x = -1, max_y = -1;
  bool empty() const { return min_x > max_x || min_y > max_y; }
};

class OccupancyGrid {
 private:
  struct Tile;

 public:
  static constexpr int kTileShift = 6;
  static constexpr int kTileSize = 1 << kTileShift;  // cells per tile edge
  static constexpr int kTileCells = kTileSize * kTileSize;

  // resolution_um > 0 (5000 = 5 mm); origin_*_um: map-frame position of the
  // lower-left corner of cell (0, 0). Throws std::invalid_argument on bad
  // parameters (startup only).
  explicit OccupancyGrid(int32_t resolution_um, int32_t origin_x_um = 0, int32_t origin_y_um = 0,
                         const LogOddsParams& params = {});
  OccupancyGrid(const OccupancyGrid& other);
  OccupancyGrid& operator=(const OccupancyGrid& other);
  OccupancyGrid(OccupancyGrid&& other) noexcept;
  OccupancyGrid& operator=(OccupancyGrid&& other) noexcept;

  int32_t resolution_um() const { return resolution_um_; }
  int32_t origin_x_um() const { return origin_x_um_; }
  int32_t origin_y_um() const { return origin_y_um_; }
  const LogOddsParams& params() const { return params_; }
  int16_t l_min() const { return l_min_; }
  int16_t l_max() const { return l_max_; }
  int16_t l_hit() const { return l_hit_; }
  int16_t l_miss() const { return l_miss_; }

  // Cell containing a map-frame point (floor division; exact, integer).
  CellIndex CellAt(int32_t x_um, int32_t y_um) const;
  // Map-frame centre of a cell, micrometres (rounded down for odd resolutions).
  void CellCentreUm(CellIndex c, int32_t* x_um, int32_t* y_um) const;

  // Log-odds of a cell; kLogOddsUnknown if never observed. Never allocates.
  int16_t Get(CellIndex c) const;
  // Get with the last tile looked up kept: a ray's cells mostly share a
  // tile, so a ray cast pays one hash lookup per tile it crosses. Valid
  // while the grid is not written.
  class Reader {
   public:
    explicit Reader(const OccupancyGrid& g) : g_(&g) {}
    int16_t Get(CellIndex c) {
      const int32_t tx = TileCoord(c.x), ty = TileCoord(c.y);
      if (!have_ || tx != tx_ || ty != ty_) {
        tile_ = g_->FindTile(tx, ty);
        tx_ = tx;
        ty_ = ty;
        have_ = true;
      }
      return tile_ ? tile_->cells[CellInTile(c)] : kLogOddsUnknown;
    }
    const OccupancyGrid& grid() const { return *g_; }

   private:
    const OccupancyGrid* g_;
    const Tile* tile_ = nullptr;
    int32_t tx_ = 0, ty_ = 0;
    bool have_ = false;
  };
  // Overwrite a cell (allocates its tile). Values outside [l_min, l_max]
  // other than kLogOddsUnknown are clamped.
  void Set(CellIndex c, int16_t log_odds);
  // One observation of a cell: occupied (hit) or free (miss).
  void ApplyHit(CellIndex c) { Apply(c, hit_); }
  void ApplyMiss(CellIndex c) { Apply(c, miss_); }
  void Apply(CellIndex c, const UpdateTable& t);

  // Trace the straight line of cells from `from` to `to` (the cells of
  // Bresenham's line, each once, both ends included): every cell but the
  // last is a miss; the last is a hit if hit_at_end, else a miss. Returns
  // the cells updated. Rays up to 2^30 cells long.
  int IntegrateRay(CellIndex from, CellIndex to, bool hit_at_end);

  // Cells covered by allocated tiles (a superset of the observed cells).
  CellBounds AllocatedBounds() const;
  // Tight bounds of the observed cells (scans the allocated tiles).
  CellBounds KnownBounds() const;
  size_t tile_count() const { return tiles_.size(); }
  // Bytes of cell storage held (shared tiles counted in full).
  size_t memory_bytes() const { return tiles_.size() * sizeof(Tile); }
  static constexpr size_t kTileBytes = sizeof(int16_t) * kTileCells;
  // The identity of each tile held (equal for tiles shared between copies),
  // appended to *out: how many distinct tiles a set of grids holds.
  void AppendTileIds(std::vector<const void*>* out) const;
  // FNV-1a 64 of the geometry and every allocated tile's coordinates and
  // cells, in allocation order: equal for grids built by the same updates,
  // on every target (bit-exactness tests).
  uint64_t ContentHash() const;

  // Map file conversion. ToMapImage writes the cells of `bounds` (default:
  // KnownBounds) as trinary values with map_server's thresholds: p >
  // occupied_thresh -> 100, p < free_thresh -> 0, otherwise or unobserved ->
  // 255. With probability_scale set, observed cells are round(100 p) instead
  // (0..100), unobserved 255.
  struct ImageOptions {
    double occupied_thresh = 0.65;
    double free_thresh = 0.196;
    bool probability_scale = false;
  };
  MapImage ToMapImage(const ImageOptions& opt) const;
  MapImage ToMapImage(const ImageOptions& opt, CellBounds bounds) const;
  // A grid holding a map image: 100 -> l_max, 0 -> l_min, 255 -> unknown,
  // 1..99 -> logit(value / 100) (clamped). The image's origin becomes the
  // grid origin, rounded to the nearest micrometre. Throws MapError for a
  // rotated origin (yaw != 0) or a resolution that is not a whole micrometre
  // count within 1 ppm.
  static OccupancyGrid FromMapImage(const MapImage& m, const LogOddsParams& params = {});

 private:
  struct Tile {
    int16_t cells[kTileCells];
  };
  static uint64_t TileKey(int32_t tx, int32_t ty) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(tx)) << 32) | static_cast<uint32_t>(ty);
  }
  static int32_t TileCoord(int32_t c) { return c >> kTileShift; }  // floor
  static int CellInTile(CellIndex c) {
    return ((c.y & (kTileSize - 1)) << kTileShift) | (c.x & (kTileSize - 1));
  }
  // Tile pointer for reading, or nullptr.
  const Tile* FindTile(int32_t tx, int32_t ty) const;
  // Tile for writing: allocates, or clones a shared tile.
  Tile* MutableTile(int32_t tx, int32_t ty);
  template <bool kXMajor>
  void TraceFree(CellIndex from, int64_t n, int32_t step, int64_t slope);
  int FindSlot(uint64_t key) const;  // hash slot of key, or -1
  void InsertSlot(uint64_t key, int32_t tile_index);
  void Rehash(size_t slots);

  int32_t resolution_um_;
  int32_t origin_x_um_, origin_y_um_;
  LogOddsParams params_;
  int16_t l_min_, l_max_, l_hit_, l_miss_;
  UpdateTable hit_, miss_;

  std::vector<std::shared_ptr<Tile>> tiles_;
  std::vector<int32_t> tile_x_, tile_y_;  // coordinates of tiles_[i]
  // Open addressing, linear probing; slot holds tile index + 1 (0 = empty).
  std::vector<uint64_t> slot_keys_;
  std::vector<int32_t> slot_tiles_;
  // Last tile written (uniquely owned), so a ray pays one hash lookup per
  // tile it crosses rather than per cell. Mutable because copying a grid
  // must drop the source's cache too (its tiles become shared).
  mutable int32_t cache_tx_ = 0, cache_ty_ = 0;
  mutable Tile* cache_tile_ = nullptr;
};

}  // namespace khep::mapping
