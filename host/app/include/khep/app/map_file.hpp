// A map file in place of the world's map: `khepd run --map FILE` (config
// navigation.map). FILE is a map_server YAML (mapping/map_io.hpp), such as
// the OUT/map.yaml an earlier run wrote of the grid it built. Everything
// that reads the known map (the localiser, the localisability layer, the
// planner's costmap, the mission, the pictures) reads this one; the world
// still gives the start pose, the nest and the food lamps, and with --sim
// the simulator still runs the world's true arena.
//
// What the log keeps (navigation.map_stored in its stored configuration),
// so a replay needs neither the file nor the user's word that it is the
// same: the decoded map whole, as run lengths of its cell values, when that
// text fits in kMaxStoredMapBytes (a map of an arena khepd built: about
// 7 kB for iar2016 at 5 mm); else only its geometry and a CRC-32 of its
// cells, and a replay reads the file again and refuses it (exit 2, both
// CRCs named) when its cells changed. A klog record holds at most 64 kB,
// the configuration with it.
//
// Checks (ConfigError naming the file and what is wrong, with units;
// khepd exits 2 before anything moves): a file that cannot be read or is no
// map, a rotated origin (khepd's maps are axis-aligned), more than
// kMaxMapFileCells cells, a map without free cells, a start pose or a nest centre outside the map
// or on an occupied cell (free or unknown is accepted: a built map leaves unexplored floor
// unknown), and --map without a world to give the start and the nest.
#ifndef KHEP_HOST_APP_MAP_FILE_HPP_
#define KHEP_HOST_APP_MAP_FILE_HPP_

#include <cstddef>
#include <cstdint>
#include <string>

#include "khep/app/khepd_config.hpp"
#include "khep/app/world_info.hpp"
#include "khep/mapping/map_io.hpp"

namespace khep::app {

// The longest map_stored text kept whole in a log (bytes).
inline constexpr size_t kMaxStoredMapBytes = 48 * 1024;

// The most cells a map file may have: the localiser's beam table takes
// 256 bytes a cell (128 headings, localisation/beam_map.hpp), so 256 MB
// here; 2.5 x 2.5 m at 2.5 mm, 5 x 5 m at 5 mm.
inline constexpr size_t kMaxMapFileCells = 1000 * 1000;

// On a built map the planner's unknown cells are floor that costs this
// much extra (planning/costmap.hpp, kFree: 48/16, a move there costs 4x
// its length): routes keep to the floor the map saw, where the localiser
// has walls to see, and cross unknown floor only where nothing else leads.
// Blocking unknown cells instead (kBlocked) strands a goal or the robot
// on unexplored floor; at cost 0 a route took the robot into the part of
// iar2016 a 5 min map had not seen, where it was lost (README.md, "Maps
// khepd built").
inline constexpr uint8_t kBuiltMapUnknownCost = 48;

// CRC-32 of a map's geometry and cells: what decides "the same map".
uint32_t MapDigest(const mapping::MapImage& m);

// The map_stored text of m: "khep-map/1 W H RES_M ORIGIN_X_M ORIGIN_Y_M
// ORIGIN_YAW_RAD CRC32 " then "cells " and the run lengths ("u120f14o2":
// f free, o occupied, u unknown, "v<value>:<count>" any other value), or
// "file" alone when the cells' text would pass max_bytes.
std::string StoredMapText(const mapping::MapImage& m, size_t max_bytes = kMaxStoredMapBytes);

// Whether a map_stored text holds the cells (else only the digest).
bool StoredMapHasCells(const std::string& text);

// Fills c->map_stored from the file c->map_path (khepd run, before the
// configuration is logged). No-op without a map. Throws ConfigError.
void StoreMapFile(Config* c);

// Puts the map c names in place of world->map: from c.map_stored when it
// holds the cells, else from the file (checked against the stored digest
// when there is one). Then checks it against the world (file comment).
// No-op when c.map_path is empty. Throws ConfigError naming c.map_path.
void UseMapFile(const Config& c, WorldInfo* world);

// Writes the map --mode slam --task mission froze (Pipeline::slam_map()) as
// path (a map_server YAML) and its .pgm beside it, each replaced whole.
// Returns "" or what failed, naming the file.
std::string WriteSlamMap(const std::string& path, const mapping::MapImage& m);

// One line on the map in use when world->map_from_file: "map FILE: W x H
// cells of R mm, x A to B m, y C to D m, P % unknown (in place of NAME's
// map)". Empty otherwise.
std::string DescribeMapFile(const WorldInfo& world);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_MAP_FILE_HPP_
