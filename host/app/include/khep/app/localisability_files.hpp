// The localisability layer of a run folder (localisation/localisability.hpp):
// localisability.pgm and localisability.yaml, and the classes the mission
// picture tints.
//
// localisability.pgm: P5, one byte a layer cell (20 mm), top row first, as
// map_server images are. 0: not free space for the robot (a wall, or
// within 25 mm of one); 1..255: how sharply the IR beams pin the position
// there, heading-free (the information averaged over 16 headings): with
// weak and strong the standard deviations along the weakest and strongest
// direction, the weak one capped at 100 mm, and sd = sqrt(weak * strong)
// (the spread of a circle of the same area), grey = 1 + 254 * (1 -
// log10(sd / 1 mm) / 2) clamped to 1..255: 255 at 1 mm, 128 at 10 mm, 1 at
// 100 mm or more (nothing seen). A straight wall alongside reads about 100
// (3 mm across it, nothing along it), a corner about 180.
// localisability.yaml: map_server's keys (image, resolution, origin,
// negate 0, mode raw) and the layer's own (cell_mm, headings, what the grey
// levels mean), so a tool can read the image back to standard deviations.
#ifndef KHEP_HOST_APP_LOCALISABILITY_FILES_HPP_
#define KHEP_HOST_APP_LOCALISABILITY_FILES_HPP_

#include <cstdint>
#include <string>

#include "khep/localisation/localisability.hpp"
#include "khep/mapping/map_io.hpp"

namespace khep::app {

// The grey level of a heading-free summary (file comment).
uint8_t LocalisabilityGrey(const localisation::Localisability::Summary& s);

// Writes dir/localisability.pgm and dir/localisability.yaml, each
// atomically. False with *error naming the file and what failed.
bool WriteLocalisabilityFiles(const std::string& dir, const localisation::Localisability& layer,
                              std::string* error);

// The layer as the classes coastal planning uses (planning::CoastalParams'
// defaults): a MapImage in the layer's cells holding 0 (open floor, or not
// free space), 1 (a wall alongside holds the position across it) or 2 (the
// position is pinned in every direction).
mapping::MapImage SightClasses(const localisation::Localisability& layer);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_LOCALISABILITY_FILES_HPP_
