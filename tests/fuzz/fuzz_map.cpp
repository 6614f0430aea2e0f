// libFuzzer target for the map_server map reader (host/mapping/map_io:
// LoadMapYaml, LoadImage8 for PGM P5/P2 and PNG). One input holds the map
// YAML and the image (fuzz_files.hpp), written as map.yaml and map.pgm (a
// PNG is recognised by its signature whatever the name); the seeds say
// "image: map.pgm". Contract checked:
//  - LoadMapYaml returns a map or throws MapError; nothing else escapes;
//  - a map it returns has width * height cells, a resolution > 0, and in
//    trinary mode only the values 0, 100 and 255;
//  - saving a trinary map and loading it again gives the same cells.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_files.hpp"
#include "khep/mapping/map_io.hpp"

using khep::fuzz::Broken;
using khep::mapping::MapError;
using khep::mapping::MapImage;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static khep::fuzz::TempDir dir;
  const std::vector<std::string_view> parts = khep::fuzz::SplitFiles(data, size, 2);
  const std::string yaml = dir.Write("map.yaml", parts[0]);
  if (parts.size() > 1)
    dir.Write("map.pgm", parts[1]);
  else
    dir.Remove("map.pgm");
  MapImage m;
  try {
    m = khep::mapping::LoadMapYaml(yaml);
  } catch (const MapError&) {
    return 0;
  }
  if (m.width <= 0 || m.height <= 0 ||
      m.cells.size() != static_cast<size_t>(m.width) * static_cast<size_t>(m.height))
    Broken("map size and cells disagree");
  if (!(m.resolution_m > 0) || !std::isfinite(m.resolution_m)) Broken("resolution not > 0");
  bool trinary = true;
  for (uint8_t v : m.cells) {
    trinary = trinary && (v == khep::mapping::kMapFree || v == khep::mapping::kMapOccupied ||
                          v == khep::mapping::kMapUnknown);
  }
  if (!trinary) return 0;  // scale or raw mode: saving thresholds them
  const std::string saved = dir.PathOf("saved.yaml");
  dir.PathOf("saved.pgm");
  MapImage back;
  try {
    khep::mapping::SaveMapYaml(saved, m);
    back = khep::mapping::LoadMapYaml(saved);
  } catch (const MapError&) {
    Broken("a loaded map could not be saved and loaded again");
  }
  if (back.width != m.width || back.height != m.height || back.cells != m.cells)
    Broken("a saved map loads back different");
  return 0;
}
