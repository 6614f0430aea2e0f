#include "khep/app/localisability_files.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "khep/io/atomic_file.hpp"
#include "khep/planning/coastal.hpp"

namespace khep::app {

namespace {
using Summary = localisation::Localisability::Summary;
constexpr int32_t kCapUm = 100000;  // the weak direction's cap, and the grey scale's end
}  // namespace

uint8_t LocalisabilityGrey(const Summary& s) {
  if (!s.free) return 0;
  const double weak = std::min<int32_t>(s.weak_sd_um, kCapUm) * 1e-3;
  const double strong = std::min<int32_t>(s.strong_sd_um, kCapUm) * 1e-3;
  const double sd_mm = std::sqrt(weak * strong);
  const double q = 1.0 - std::log10(std::max(sd_mm, 1e-3)) / 2.0;
  return static_cast<uint8_t>(1 + std::lround(254 * std::clamp(q, 0.0, 1.0)));
}

bool WriteLocalisabilityFiles(const std::string& dir, const localisation::Localisability& layer,
                              std::string* error) {
  const int w = layer.width(), h = layer.height();
  std::string pgm = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  const size_t header = pgm.size();
  pgm.resize(header + static_cast<size_t>(w) * static_cast<size_t>(h));
  for (int iy = 0; iy < h; iy++) {
    for (int ix = 0; ix < w; ix++) {
      const size_t row = static_cast<size_t>(h - 1 - iy);  // top row first
      pgm[header + row * static_cast<size_t>(w) + static_cast<size_t>(ix)] =
          static_cast<char>(LocalisabilityGrey(layer.AtCell(ix, iy)));
    }
  }
  io::IoError e = io::WriteFileAtomically(dir + "/localisability.pgm", pgm);
  if (!e.ok()) {
    *error = e.message;
    return false;
  }
  char origin[96];
  std::snprintf(origin, sizeof(origin), "[%.6f, %.6f, 0.0]", layer.origin_x_um() * 1e-6,
                layer.origin_y_um() * 1e-6);
  std::ostringstream y;
  y << "# Where the robot can see (khepd; host/app/OUTPUTS.md): how sharply the\n"
       "# IR beams pin the position in each cell, heading-free.\n"
       "image: localisability.pgm\n"
       "resolution: "
    << layer.cell_um() * 1e-6
    << "\n"
       "origin: "
    << origin
    << "\n"
       "negate: 0\n"
       "mode: raw\n"
       "cell_mm: "
    << layer.cell_um() / 1000.0 << "\n"
    << "headings: " << layer.headings() << "\n"
    << "# grey 0: not free space for the robot; 1..255: sd = sqrt(weak * strong)\n"
       "# (standard deviations along the weakest and strongest direction, the\n"
       "# weak one capped at 100 mm), grey = 1 + 254 * (1 - log10(sd / 1 mm) / 2):\n"
       "grey_255_sd_mm: 1\n"
       "grey_128_sd_mm: 10\n"
       "grey_1_sd_mm: 100\n";
  e = io::WriteFileAtomically(dir + "/localisability.yaml", y.str());
  if (!e.ok()) {
    *error = e.message;
    return false;
  }
  return true;
}

mapping::MapImage SightClasses(const localisation::Localisability& layer) {
  const planning::CoastalParams p;
  mapping::MapImage m;
  m.width = layer.width();
  m.height = layer.height();
  m.resolution_m = layer.cell_um() * 1e-6;
  m.origin_x_m = layer.origin_x_um() * 1e-6;
  m.origin_y_m = layer.origin_y_um() * 1e-6;
  m.cells.assign(static_cast<size_t>(m.width) * static_cast<size_t>(m.height), 0);
  for (int iy = 0; iy < m.height; iy++) {
    for (int ix = 0; ix < m.width; ix++) {
      const Summary s = layer.AtCell(ix, iy);
      if (!s.free) continue;
      uint8_t v = 0;
      if (s.weak_sd_um <= p.pin_sd_m * 1e6)
        v = 2;
      else if (s.strong_sd_um <= p.wall_sd_m * 1e6)
        v = 1;
      m.cells[static_cast<size_t>(iy) * static_cast<size_t>(m.width) + ix] = v;
    }
  }
  return m;
}

}  // namespace khep::app
