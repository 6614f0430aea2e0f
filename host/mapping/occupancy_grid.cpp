#include "khep/mapping/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace khep::mapping {

int16_t LogOddsFromProbability(double p) {
  if (!(p > 0)) return -32767;
  if (!(p < 1)) return 32767;
  const double l = std::round(std::log(p / (1 - p)) * kLogOddsPerNat);
  return static_cast<int16_t>(std::clamp(l, -32767.0, 32767.0));
}

double ProbabilityFromLogOdds(int16_t l) {
  if (l == kLogOddsUnknown) return 0.5;
  return 1.0 / (1.0 + std::exp(-static_cast<double>(l) / kLogOddsPerNat));
}

UpdateTable::UpdateTable(int delta, int16_t l_min, int16_t l_max) {
  auto t = std::make_shared<std::vector<int16_t>>(65536);
  for (int i = 0; i < 65536; i++) {
    const int16_t old = static_cast<int16_t>(static_cast<uint16_t>(i));
    const int base = old == kLogOddsUnknown ? 0 : old;
    (*t)[static_cast<size_t>(i)] = static_cast<int16_t>(
        std::clamp(base + delta, static_cast<int>(l_min), static_cast<int>(l_max)));
  }
  entries_ = t->data();
  table_ = std::move(t);
}

void OccupancyGrid::AppendTileIds(std::vector<const void*>* out) const {
  for (const std::shared_ptr<Tile>& t : tiles_) out->push_back(t.get());
}

uint64_t OccupancyGrid::ContentHash() const {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](uint32_t v) {
    for (int b = 0; b < 4; b++) h = (h ^ ((v >> (8 * b)) & 0xFFu)) * 1099511628211ull;
  };
  mix(static_cast<uint32_t>(resolution_um_));
  mix(static_cast<uint32_t>(origin_x_um_));
  mix(static_cast<uint32_t>(origin_y_um_));
  for (size_t i = 0; i < tiles_.size(); i++) {
    mix(static_cast<uint32_t>(tile_x_[i]));
    mix(static_cast<uint32_t>(tile_y_[i]));
    for (int16_t c : tiles_[i]->cells) mix(static_cast<uint16_t>(c));
  }
  return h;
}

OccupancyGrid::OccupancyGrid(int32_t resolution_um, int32_t origin_x_um, int32_t origin_y_um,
                             const LogOddsParams& params)
    : resolution_um_(resolution_um),
      origin_x_um_(origin_x_um),
      origin_y_um_(origin_y_um),
      params_(params) {
  if (resolution_um <= 0) throw std::invalid_argument("OccupancyGrid: resolution_um must be > 0");
  if (!(params.p_min > 0 && params.p_min < 0.5 && params.p_max > 0.5 && params.p_max < 1))
    throw std::invalid_argument("OccupancyGrid: need 0 < p_min < 0.5 < p_max < 1");
  if (!(params.p_miss > 0 && params.p_miss < 0.5 && params.p_hit > 0.5 && params.p_hit < 1))
    throw std::invalid_argument("OccupancyGrid: need 0 < p_miss < 0.5 < p_hit < 1");
  l_min_ = LogOddsFromProbability(params.p_min);
  l_max_ = LogOddsFromProbability(params.p_max);
  l_hit_ = LogOddsFromProbability(params.p_hit);
  l_miss_ = LogOddsFromProbability(params.p_miss);
  hit_ = UpdateTable(l_hit_, l_min_, l_max_);
  miss_ = UpdateTable(l_miss_, l_min_, l_max_);
  Rehash(64);
}

OccupancyGrid::OccupancyGrid(const OccupancyGrid& other)
    : resolution_um_(other.resolution_um_),
      origin_x_um_(other.origin_x_um_),
      origin_y_um_(other.origin_y_um_),
      params_(other.params_),
      l_min_(other.l_min_),
      l_max_(other.l_max_),
      l_hit_(other.l_hit_),
      l_miss_(other.l_miss_),
      hit_(other.hit_),
      miss_(other.miss_),
      tiles_(other.tiles_),
      tile_x_(other.tile_x_),
      tile_y_(other.tile_y_),
      slot_keys_(other.slot_keys_),
      slot_tiles_(other.slot_tiles_) {
  // The source's cached tile is shared from now on: it must look it up again
  // (and clone) before its next write.
  other.cache_tile_ = nullptr;
}

OccupancyGrid::OccupancyGrid(OccupancyGrid&& other) noexcept
    : resolution_um_(other.resolution_um_),
      origin_x_um_(other.origin_x_um_),
      origin_y_um_(other.origin_y_um_),
      params_(other.params_),
      l_min_(other.l_min_),
      l_max_(other.l_max_),
      l_hit_(other.l_hit_),
      l_miss_(other.l_miss_),
      hit_(std::move(other.hit_)),
      miss_(std::move(other.miss_)),
      tiles_(std::move(other.tiles_)),
      tile_x_(std::move(other.tile_x_)),
      tile_y_(std::move(other.tile_y_)),
      slot_keys_(std::move(other.slot_keys_)),
      slot_tiles_(std::move(other.slot_tiles_)),
      cache_tx_(other.cache_tx_),
      cache_ty_(other.cache_ty_),
      cache_tile_(other.cache_tile_) {
  other.cache_tile_ = nullptr;
}

OccupancyGrid& OccupancyGrid::operator=(OccupancyGrid&& other) noexcept {
  if (this != &other) {
    resolution_um_ = other.resolution_um_;
    origin_x_um_ = other.origin_x_um_;
    origin_y_um_ = other.origin_y_um_;
    params_ = other.params_;
    l_min_ = other.l_min_;
    l_max_ = other.l_max_;
    l_hit_ = other.l_hit_;
    l_miss_ = other.l_miss_;
    hit_ = std::move(other.hit_);
    miss_ = std::move(other.miss_);
    tiles_ = std::move(other.tiles_);
    tile_x_ = std::move(other.tile_x_);
    tile_y_ = std::move(other.tile_y_);
    slot_keys_ = std::move(other.slot_keys_);
    slot_tiles_ = std::move(other.slot_tiles_);
    cache_tx_ = other.cache_tx_;
    cache_ty_ = other.cache_ty_;
    cache_tile_ = other.cache_tile_;
    other.cache_tile_ = nullptr;
  }
  return *this;
}

OccupancyGrid& OccupancyGrid::operator=(const OccupancyGrid& other) {
  if (this != &other) {
    OccupancyGrid copy(other);
    *this = std::move(copy);
  }
  return *this;
}

CellIndex OccupancyGrid::CellAt(int32_t x_um, int32_t y_um) const {
  auto floor_div = [](int64_t a, int64_t b) {
    int64_t q = a / b;
    if ((a % b != 0) && (a < 0)) q--;
    return static_cast<int32_t>(q);
  };
  return {floor_div(static_cast<int64_t>(x_um) - origin_x_um_, resolution_um_),
          floor_div(static_cast<int64_t>(y_um) - origin_y_um_, resolution_um_)};
}

void OccupancyGrid::CellCentreUm(CellIndex c, int32_t* x_um, int32_t* y_um) const {
  *x_um = static_cast<int32_t>(origin_x_um_ + static_cast<int64_t>(c.x) * resolution_um_ +
                               resolution_um_ / 2);
  *y_um = static_cast<int32_t>(origin_y_um_ + static_cast<int64_t>(c.y) * resolution_um_ +
                               resolution_um_ / 2);
}

void OccupancyGrid::Rehash(size_t slots) {
  slot_keys_.assign(slots, 0);
  slot_tiles_.assign(slots, 0);
  for (size_t i = 0; i < tiles_.size(); i++)
    InsertSlot(TileKey(tile_x_[i], tile_y_[i]), static_cast<int32_t>(i));
}

static inline size_t HashSlot(uint64_t key, size_t mask) {
  // Fibonacci hashing (Knuth, TAOCP vol. 3, 6.4): the high bits mix all of the key.
  return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> 40) & mask;
}

int OccupancyGrid::FindSlot(uint64_t key) const {
  const size_t mask = slot_keys_.size() - 1;
  for (size_t s = HashSlot(key, mask);; s = (s + 1) & mask) {
    if (slot_tiles_[s] == 0) return -1;
    if (slot_keys_[s] == key) return static_cast<int>(s);
  }
}

void OccupancyGrid::InsertSlot(uint64_t key, int32_t tile_index) {
  const size_t mask = slot_keys_.size() - 1;
  size_t s = HashSlot(key, mask);
  while (slot_tiles_[s] != 0) s = (s + 1) & mask;
  slot_keys_[s] = key;
  slot_tiles_[s] = tile_index + 1;
}

const OccupancyGrid::Tile* OccupancyGrid::FindTile(int32_t tx, int32_t ty) const {
  const int s = FindSlot(TileKey(tx, ty));
  return s < 0 ? nullptr : tiles_[static_cast<size_t>(slot_tiles_[s] - 1)].get();
}

OccupancyGrid::Tile* OccupancyGrid::MutableTile(int32_t tx, int32_t ty) {
  if (cache_tile_ && tx == cache_tx_ && ty == cache_ty_) return cache_tile_;
  const uint64_t key = TileKey(tx, ty);
  const int s = FindSlot(key);
  Tile* t;
  if (s >= 0) {
    std::shared_ptr<Tile>& p = tiles_[static_cast<size_t>(slot_tiles_[s] - 1)];
    if (p.use_count() > 1) p = std::make_shared<Tile>(*p);  // copy on write
    t = p.get();
  } else {
    auto p = std::make_shared<Tile>();
    std::fill(std::begin(p->cells), std::end(p->cells), kLogOddsUnknown);
    t = p.get();
    tiles_.push_back(std::move(p));
    tile_x_.push_back(tx);
    tile_y_.push_back(ty);
    if (2 * tiles_.size() > slot_keys_.size()) {
      Rehash(2 * slot_keys_.size());
    } else {
      InsertSlot(key, static_cast<int32_t>(tiles_.size() - 1));
    }
  }
  cache_tx_ = tx;
  cache_ty_ = ty;
  cache_tile_ = t;
  return t;
}

int16_t OccupancyGrid::Get(CellIndex c) const {
  const Tile* t = FindTile(TileCoord(c.x), TileCoord(c.y));
  return t ? t->cells[CellInTile(c)] : kLogOddsUnknown;
}

void OccupancyGrid::Set(CellIndex c, int16_t log_odds) {
  if (log_odds != kLogOddsUnknown) log_odds = std::clamp(log_odds, l_min_, l_max_);
  MutableTile(TileCoord(c.x), TileCoord(c.y))->cells[CellInTile(c)] = log_odds;
}

void OccupancyGrid::Apply(CellIndex c, const UpdateTable& t) {
  int16_t& v = MutableTile(TileCoord(c.x), TileCoord(c.y))->cells[CellInTile(c)];
  v = t(v);
}

template <bool kXMajor>
void OccupancyGrid::TraceFree(CellIndex from, int64_t n, int32_t step, int64_t slope) {
  int32_t major = kXMajor ? from.x : from.y;
  int64_t minor_q32 = (static_cast<int64_t>(kXMajor ? from.y : from.x) << 32) + (int64_t{1} << 31);
  int32_t tx = TileCoord(from.x), ty = TileCoord(from.y);
  Tile* tile = MutableTile(tx, ty);
  for (int64_t k = 0; k < n; k++) {
    const int32_t minor = static_cast<int32_t>(minor_q32 >> 32);
    const CellIndex c = kXMajor ? CellIndex{major, minor} : CellIndex{minor, major};
    const int32_t ntx = TileCoord(c.x), nty = TileCoord(c.y);
    if (ntx != tx || nty != ty) {
      tx = ntx;
      ty = nty;
      tile = MutableTile(tx, ty);
    }
    int16_t& v = tile->cells[CellInTile(c)];
    v = miss_(v);
    major += step;
    minor_q32 += slope;
  }
}

int OccupancyGrid::IntegrateRay(CellIndex from, CellIndex to, bool hit_at_end) {
  // A digital differential analyser along the major axis: one cell per
  // major step, the minor coordinate kept in 32.32 fixed point from the
  // centre of the first cell. It visits the cells of Bresenham's line (up
  // to ties) without Bresenham's loop-carried compare-and-correct, so
  // successive cell updates overlap in the pipeline.
  const int64_t dx = static_cast<int64_t>(to.x) - from.x;
  const int64_t dy = static_cast<int64_t>(to.y) - from.y;
  const bool x_major = std::llabs(dx) >= std::llabs(dy);
  const int64_t n = x_major ? std::llabs(dx) : std::llabs(dy);  // steps; n + 1 cells
  const int32_t step = (x_major ? dx : dy) >= 0 ? 1 : -1;
  const int64_t dminor = x_major ? dy : dx;
  const int64_t slope = n == 0 ? 0 : (dminor * (int64_t{1} << 32)) / n;  // |slope| <= 2^32
  if (x_major) {
    TraceFree<true>(from, n, step, slope);
  } else {
    TraceFree<false>(from, n, step, slope);
  }
  Apply(to, hit_at_end ? hit_ : miss_);
  return static_cast<int>(n + 1);
}

CellBounds OccupancyGrid::AllocatedBounds() const {
  CellBounds b;
  if (tiles_.empty()) return b;
  b.min_x = b.min_y = INT32_MAX;
  b.max_x = b.max_y = INT32_MIN;
  for (size_t i = 0; i < tiles_.size(); i++) {
    b.min_x = std::min(b.min_x, tile_x_[i] * kTileSize);
    b.min_y = std::min(b.min_y, tile_y_[i] * kTileSize);
    b.max_x = std::max(b.max_x, tile_x_[i] * kTileSize + kTileSize - 1);
    b.max_y = std::max(b.max_y, tile_y_[i] * kTileSize + kTileSize - 1);
  }
  return b;
}

CellBounds OccupancyGrid::KnownBounds() const {
  CellBounds b;
  b.min_x = b.min_y = INT32_MAX;
  b.max_x = b.max_y = INT32_MIN;
  bool any = false;
  for (size_t i = 0; i < tiles_.size(); i++) {
    const Tile& t = *tiles_[i];
    for (int j = 0; j < kTileCells; j++) {
      if (t.cells[j] == kLogOddsUnknown) continue;
      const int32_t x = tile_x_[i] * kTileSize + (j & (kTileSize - 1));
      const int32_t y = tile_y_[i] * kTileSize + (j >> kTileShift);
      b.min_x = std::min(b.min_x, x);
      b.max_x = std::max(b.max_x, x);
      b.min_y = std::min(b.min_y, y);
      b.max_y = std::max(b.max_y, y);
      any = true;
    }
  }
  return any ? b : CellBounds{};
}

MapImage OccupancyGrid::ToMapImage(const ImageOptions& opt) const {
  return ToMapImage(opt, KnownBounds());
}

MapImage OccupancyGrid::ToMapImage(const ImageOptions& opt, CellBounds bounds) const {
  MapImage m;
  m.resolution_m = resolution_um_ * 1e-6;
  if (bounds.empty()) {
    m.origin_x_m = origin_x_um_ * 1e-6;
    m.origin_y_m = origin_y_um_ * 1e-6;
    return m;
  }
  m.width = bounds.max_x - bounds.min_x + 1;
  m.height = bounds.max_y - bounds.min_y + 1;
  m.origin_x_m = (origin_x_um_ + static_cast<int64_t>(bounds.min_x) * resolution_um_) * 1e-6;
  m.origin_y_m = (origin_y_um_ + static_cast<int64_t>(bounds.min_y) * resolution_um_) * 1e-6;
  m.cells.assign(static_cast<size_t>(m.width) * static_cast<size_t>(m.height), kMapUnknown);
  // Threshold in log-odds once, not per cell.
  const double occ = std::log(opt.occupied_thresh / (1 - opt.occupied_thresh)) * kLogOddsPerNat;
  const double fre = std::log(opt.free_thresh / (1 - opt.free_thresh)) * kLogOddsPerNat;
  std::vector<uint8_t> prob(65536, kMapUnknown);
  for (int i = 0; i < 65536; i++) {
    const int16_t l = static_cast<int16_t>(static_cast<uint16_t>(i));
    if (l == kLogOddsUnknown) continue;
    uint8_t v;
    if (opt.probability_scale)
      v = static_cast<uint8_t>(std::lround(100 * ProbabilityFromLogOdds(l)));
    else if (l > occ)
      v = kMapOccupied;
    else if (l < fre)
      v = kMapFree;
    else
      v = kMapUnknown;
    prob[static_cast<size_t>(i)] = v;
  }
  for (int32_t ty = TileCoord(bounds.min_y); ty <= TileCoord(bounds.max_y); ty++) {
    for (int32_t tx = TileCoord(bounds.min_x); tx <= TileCoord(bounds.max_x); tx++) {
      const Tile* t = FindTile(tx, ty);
      if (!t) continue;
      const int32_t x0 = std::max(bounds.min_x, tx * kTileSize);
      const int32_t x1 = std::min(bounds.max_x, tx * kTileSize + kTileSize - 1);
      const int32_t y0 = std::max(bounds.min_y, ty * kTileSize);
      const int32_t y1 = std::min(bounds.max_y, ty * kTileSize + kTileSize - 1);
      for (int32_t y = y0; y <= y1; y++) {
        for (int32_t x = x0; x <= x1; x++) {
          const int16_t l = t->cells[CellInTile({x, y})];
          m.cells[static_cast<size_t>(y - bounds.min_y) * m.width + (x - bounds.min_x)] =
              prob[static_cast<uint16_t>(l)];
        }
      }
    }
  }
  return m;
}

OccupancyGrid OccupancyGrid::FromMapImage(const MapImage& m, const LogOddsParams& params) {
  if (std::fabs(m.origin_yaw_rad) > 1e-9)
    throw MapError("FromMapImage: origin yaw " + std::to_string(m.origin_yaw_rad) +
                   " rad is not supported (rotate the map image instead)");
  const double res_um = m.resolution_m * 1e6;
  const int32_t r = static_cast<int32_t>(std::lround(res_um));
  if (r <= 0 || std::fabs(res_um - r) > 1e-6 * res_um)
    throw MapError("FromMapImage: resolution " + std::to_string(m.resolution_m) +
                   " m is not a whole number of micrometres");
  if (m.cells.size() != static_cast<size_t>(m.width) * static_cast<size_t>(m.height))
    throw MapError("FromMapImage: cells.size() != width * height");
  OccupancyGrid g(r, static_cast<int32_t>(std::lround(m.origin_x_m * 1e6)),
                  static_cast<int32_t>(std::lround(m.origin_y_m * 1e6)), params);
  for (int iy = 0; iy < m.height; iy++) {
    for (int ix = 0; ix < m.width; ix++) {
      const uint8_t v = m.cells[static_cast<size_t>(iy) * m.width + ix];
      int16_t l;
      if (v == kMapOccupied)
        l = g.l_max_;
      else if (v == kMapFree)
        l = g.l_min_;
      else if (v > 100)
        l = kLogOddsUnknown;
      else
        l = LogOddsFromProbability(v / 100.0);
      g.Set({ix, iy}, l);
    }
  }
  return g;
}

}  // namespace khep::mapping
