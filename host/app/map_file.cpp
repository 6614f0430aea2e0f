#include "khep/app/map_file.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "khep/log/klog.hpp"

namespace khep::app {
namespace {

constexpr const char* kMagic = "khep-map/1";
// The most cells a stored map may claim, so a damaged or hand-made text
// cannot make khepd allocate without bound.
constexpr uint64_t kMaxStoredCells = kMaxMapFileCells;

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string Metres(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

std::string Hex32(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}

// The geometry part of the stored text, digest included.
std::string Header(const mapping::MapImage& m) {
  return std::string(kMagic) + " " + std::to_string(m.width) + " " + std::to_string(m.height) +
         " " + Num(m.resolution_m) + " " + Num(m.origin_x_m) + " " + Num(m.origin_y_m) + " " +
         Num(m.origin_yaw_rad) + " " + Hex32(MapDigest(m));
}

std::string RunLengths(const mapping::MapImage& m) {
  std::string out;
  size_t i = 0;
  while (i < m.cells.size()) {
    const uint8_t v = m.cells[i];
    size_t j = i + 1;
    while (j < m.cells.size() && m.cells[j] == v) j++;
    if (v == mapping::kMapFree) {
      out += 'f';
    } else if (v == mapping::kMapOccupied) {
      out += 'o';
    } else if (v == mapping::kMapUnknown) {
      out += 'u';
    } else {
      out += 'v' + std::to_string(v) + ':';
    }
    out += std::to_string(j - i);
    i = j;
  }
  return out;
}

struct Stored {
  mapping::MapImage geometry;  // cells only when has_cells
  uint32_t digest = 0;
  bool has_cells = false;
};

// Parses a map_stored text. Throws ConfigError naming what.
Stored ParseStored(const std::string& text, const std::string& what) {
  auto bad = [&](const std::string& why) {
    throw ConfigError(what + ": " + why + " (khepd writes this field: is the log damaged?)");
  };
  std::istringstream in(text);
  std::string magic, digest, kind;
  Stored s;
  mapping::MapImage& m = s.geometry;
  if (!(in >> magic) || magic != kMagic) bad("not a khep map text (it starts '" + magic + "')");
  if (!(in >> m.width >> m.height >> m.resolution_m >> m.origin_x_m >> m.origin_y_m >>
        m.origin_yaw_rad >> digest >> kind))
    bad("its header is cut or malformed");
  if (m.width <= 0 || m.height <= 0 ||
      static_cast<uint64_t>(m.width) * static_cast<uint64_t>(m.height) > kMaxStoredCells)
    bad("size " + std::to_string(m.width) + " x " + std::to_string(m.height) +
        " cells is empty or over " + std::to_string(kMaxStoredCells) + " cells");
  if (!(m.resolution_m > 0) || !std::isfinite(m.origin_x_m) || !std::isfinite(m.origin_y_m))
    bad("resolution or origin is not a number");
  char* end = nullptr;
  s.digest = static_cast<uint32_t>(std::strtoul(digest.c_str(), &end, 16));
  if (digest.size() != 10 || *end != '\0')
    bad("digest '" + digest + "' is not 0x and 8 hex digits");
  if (kind == "file") return s;
  if (kind != "cells") bad("expected 'cells' or 'file' after the digest, got '" + kind + "'");
  std::string runs;
  in >> runs;
  const size_t n = static_cast<size_t>(m.width) * static_cast<size_t>(m.height);
  m.cells.reserve(n);
  size_t k = 0;
  while (k < runs.size()) {
    const char c = runs[k++];
    int v = 0;
    if (c == 'f') {
      v = mapping::kMapFree;
    } else if (c == 'o') {
      v = mapping::kMapOccupied;
    } else if (c == 'u') {
      v = mapping::kMapUnknown;
    } else if (c == 'v') {
      const size_t colon = runs.find(':', k);
      if (colon == std::string::npos || colon == k || colon - k > 3) bad("a 'v' run has no value");
      v = std::atoi(runs.substr(k, colon - k).c_str());
      if (v > 255) bad("a cell value over 255");
      k = colon + 1;
    } else {
      bad(std::string("unexpected '") + c + "' in the cells at character " + std::to_string(k));
    }
    size_t digits = 0;
    uint64_t count = 0;
    while (k < runs.size() && runs[k] >= '0' && runs[k] <= '9' && digits < 10) {
      count = count * 10 + static_cast<uint64_t>(runs[k++] - '0');
      digits++;
    }
    if (count == 0 || m.cells.size() + count > n) bad("the runs do not add up to width x height");
    m.cells.insert(m.cells.end(), count, static_cast<uint8_t>(v));
  }
  if (m.cells.size() != n) bad("the runs do not add up to width x height");
  if (MapDigest(m) != s.digest) bad("its cells do not match its digest " + digest);
  s.has_cells = true;
  return s;
}

bool Occupied(uint8_t v) { return v >= 65 && v <= 100; }

// A point of the world (start, nest) must be on the map's free or unknown
// floor.
void CheckPointOnFloor(const std::string& file, const mapping::MapImage& m, const char* what,
                       double x_m, double y_m) {
  const int ix = static_cast<int>(std::floor((x_m - m.origin_x_m) / m.resolution_m));
  const int iy = static_cast<int>(std::floor((y_m - m.origin_y_m) / m.resolution_m));
  const std::string at = "(" + Metres(x_m) + ", " + Metres(y_m) + ") m";
  if (ix < 0 || iy < 0 || ix >= m.width || iy >= m.height) {
    throw ConfigError(
        file + ": the world's " + what + " " + at + " lies outside the map, which covers x " +
        Metres(m.origin_x_m) + " to " + Metres(m.origin_x_m + m.width * m.resolution_m) + " m, y " +
        Metres(m.origin_y_m) + " to " + Metres(m.origin_y_m + m.height * m.resolution_m) +
        " m (was it built in another arena?)");
  }
  if (Occupied(m.at(ix, iy))) {
    throw ConfigError(file + ": the world's " + what + " " + at + " is on an occupied cell (" +
                      std::to_string(ix) + ", " + std::to_string(iy) +
                      ") of the map: it must be on free or unknown floor (was the map built in "
                      "another arena?)");
  }
}

void CheckSize(const std::string& file, const mapping::MapImage& m) {
  if (m.cells.size() <= kMaxMapFileCells) return;
  throw ConfigError(file + ": " + std::to_string(m.width) + " x " + std::to_string(m.height) +
                    " cells, over the " + std::to_string(kMaxMapFileCells) +
                    " khepd localises on (its beam table takes 256 bytes a cell): save it "
                    "coarser or cropped");
}

}  // namespace

uint32_t MapDigest(const mapping::MapImage& m) {
  const std::string geometry = std::to_string(m.width) + " " + std::to_string(m.height) + " " +
                               Num(m.resolution_m) + " " + Num(m.origin_x_m) + " " +
                               Num(m.origin_y_m) + " " + Num(m.origin_yaw_rad);
  uint32_t crc = log::Crc32(reinterpret_cast<const uint8_t*>(geometry.data()), geometry.size());
  return log::Crc32(m.cells.data(), m.cells.size(), crc);
}

std::string StoredMapText(const mapping::MapImage& m, size_t max_bytes) {
  const std::string head = Header(m);
  const std::string runs = RunLengths(m);
  if (head.size() + 7 + runs.size() > max_bytes) return head + " file";
  return head + " cells " + runs;
}

bool StoredMapHasCells(const std::string& text) {
  return text.find(" cells ") != std::string::npos;
}

void StoreMapFile(Config* c) {
  if (c->map_path.empty()) return;
  mapping::MapImage m;
  try {
    m = mapping::LoadMapYaml(c->map_path);
  } catch (const mapping::MapError& e) {
    throw ConfigError(std::string("--map: ") + e.what());
  }
  CheckSize(c->map_path, m);
  c->map_stored = StoredMapText(m);
}

void UseMapFile(const Config& c, WorldInfo* world) {
  if (c.map_path.empty()) return;
  const std::string& file = c.map_path;
  if (world->path.empty()) {
    throw ConfigError("--map " + file +
                      ": needs a world (--world W or --sim W) for the start pose, the nest and "
                      "the food lamps");
  }
  mapping::MapImage m;
  if (!c.map_stored.empty()) {
    Stored s = ParseStored(c.map_stored, file + " (navigation.map_stored)");
    if (s.has_cells) {
      m = std::move(s.geometry);
    } else {
      try {
        m = mapping::LoadMapYaml(file);
      } catch (const mapping::MapError& e) {
        throw ConfigError(std::string(e.what()) +
                          " (the log keeps only this map's digest: its cells were over " +
                          std::to_string(kMaxStoredMapBytes / 1024) + " KiB)");
      }
      if (const uint32_t now = MapDigest(m); now != s.digest) {
        throw ConfigError(
            file + ": the map changed since the run (CRC-32 of its cells " + Hex32(s.digest) +
            " then, " + Hex32(now) + " now); the log keeps only the digest of a map over " +
            std::to_string(kMaxStoredMapBytes / 1024) + " KiB, so it replays only on the same map");
      }
    }
  } else {
    try {
      m = mapping::LoadMapYaml(file);
    } catch (const mapping::MapError& e) {
      throw ConfigError(std::string("--map: ") + e.what());
    }
  }
  if (std::fabs(m.origin_yaw_rad) > 1e-9) {
    throw ConfigError(file + ": field 'origin': yaw " + Metres(m.origin_yaw_rad) +
                      " rad; khepd takes maps whose axes are the world's (yaw 0)");
  }
  CheckSize(file, m);
  size_t free_cells = 0;
  for (uint8_t v : m.cells) free_cells += v == mapping::kMapFree;
  if (free_cells == 0) throw ConfigError(file + ": the map has no free cell");
  CheckPointOnFloor(file, m, "start pose", world->start_x_m, world->start_y_m);
  CheckPointOnFloor(file, m, "nest centre", world->nest_x_m, world->nest_y_m);
  world->map = std::move(m);
  world->map_path = file;
  world->has_map = true;
  world->map_from_file = true;
}

std::string WriteSlamMap(const std::string& path, const mapping::MapImage& m) {
  try {
    mapping::SaveMapYaml(path, m);
  } catch (const std::exception& e) {
    return std::string("the map slam built not saved: ") + e.what();
  }
  return "";
}

std::string DescribeMapFile(const WorldInfo& w) {
  if (!w.map_from_file) return "";
  const mapping::MapImage& m = w.map;
  size_t unknown = 0;
  for (uint8_t v : m.cells) unknown += v == mapping::kMapUnknown;
  char b[512];
  std::snprintf(b, sizeof b,
                ": %d x %d cells of %.1f mm, x %.3f to %.3f m, y %.3f to %.3f m, %.0f %% unknown "
                "(in place of %s's map)",
                m.width, m.height, m.resolution_m * 1000, m.origin_x_m,
                m.origin_x_m + m.width * m.resolution_m, m.origin_y_m,
                m.origin_y_m + m.height * m.resolution_m,
                m.cells.empty() ? 0.0 : 100.0 * unknown / m.cells.size(), w.name.c_str());
  return "map " + w.map_path + b;
}

}  // namespace khep::app
