#include "khep/mapping/map_io.hpp"

#include <png.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>

#include "khep/io/atomic_file.hpp"

namespace khep::mapping {

uint8_t MapImage::at(int ix, int iy) const {
  if (ix < 0 || iy < 0 || ix >= width || iy >= height) return kMapUnknown;
  return cells[static_cast<size_t>(iy) * static_cast<size_t>(width) + static_cast<size_t>(ix)];
}

namespace {

// The largest image read, in pixels (PGM and PNG alike), and the largest
// interlaced PNG, whose rows must all be held at once (4 bytes a pixel).
constexpr size_t kMaxImageCells = 400u * 1000 * 1000;
constexpr size_t kMaxInterlacedPngCells = 16u * 1000 * 1000;

[[noreturn]] void Fail(const std::string& file, const std::string& what) {
  throw MapError(file + ": " + what);
}

// Fails unless path is a regular file (a directory or a pipe is named as
// such, not as an unreadable image).
void RequireRegularFile(const std::string& path, const char* what) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
    Fail(path, std::string("cannot open ") + what + ": " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) Fail(path, std::string("is a directory, not ") + what);
  if (!S_ISREG(st.st_mode)) Fail(path, std::string("not a regular file, not ") + what);
}

std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// PGM header token reader: skips whitespace and '#' comments.
struct PgmReader {
  const std::string& s;
  const std::string& path;
  size_t pos = 0;

  void SkipSpace() {
    while (pos < s.size()) {
      char c = s[pos];
      if (c == '#') {
        while (pos < s.size() && s[pos] != '\n' && s[pos] != '\r') pos++;
      } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f') {
        pos++;
      } else {
        break;
      }
    }
  }
  long Number(const char* field) {
    SkipSpace();
    if (pos >= s.size() || s[pos] < '0' || s[pos] > '9')
      Fail(path, std::string("PGM header: bad or missing ") + field);
    long v = 0;
    while (pos < s.size() && s[pos] >= '0' && s[pos] <= '9') {
      v = v * 10 + (s[pos] - '0');
      if (v > 1000000000L) Fail(path, std::string("PGM header: ") + field + " too large");
      pos++;
    }
    return v;
  }
};

GreyImage LoadPgm(const std::string& path, const std::string& data) {
  PgmReader r{data, path};
  const bool binary = data[1] == '5';
  r.pos = 2;
  GreyImage img;
  const long w = r.Number("width");
  const long h = r.Number("height");
  const long maxval = r.Number("maxval");
  if (w <= 0 || h <= 0) Fail(path, "PGM header: width and height must be > 0");
  if (static_cast<size_t>(w) * static_cast<size_t>(h) > kMaxImageCells)
    Fail(path, "PGM header: image too large");
  if (maxval < 1 || maxval > 255)
    Fail(path, "PGM header: maxval " + std::to_string(maxval) +
                   " (only 8-bit images, maxval 1..255, are supported)");
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  // The raster must be there before memory is taken for it, so a short
  // file cannot make the reader allocate what its header claims: P5 holds
  // a byte a pixel after one whitespace byte, P2 at least a digit and a
  // separator a pixel.
  const size_t left = r.pos < data.size() ? data.size() - r.pos : 0;
  const size_t need = binary ? n + 1 : 2 * n;
  if (left < need)
    Fail(path, "PGM: raster truncated (" + std::to_string(left) + " bytes after the header, " +
                   std::to_string(w) + " x " + std::to_string(h) + " pixels need " +
                   (binary ? "" : "at least ") + std::to_string(need) + ")");
  img.grey.resize(n);
  img.alpha.assign(n, 255);
  auto scale = [maxval](long v) {
    return static_cast<uint8_t>(maxval == 255 ? v : (v * 255 + maxval / 2) / maxval);
  };
  if (binary) {
    // Exactly one whitespace byte separates maxval from the raster.
    r.pos++;
    for (size_t i = 0; i < n; i++) {
      long v = static_cast<uint8_t>(data[r.pos + i]);
      if (v > maxval) Fail(path, "PGM: pixel " + std::to_string(i) + " exceeds maxval");
      img.grey[i] = scale(v);
    }
  } else {
    for (size_t i = 0; i < n; i++) {
      long v = r.Number("pixel");
      if (v > maxval) Fail(path, "PGM: pixel " + std::to_string(i) + " exceeds maxval");
      img.grey[i] = scale(v);
    }
  }
  return img;
}

struct PngFile {
  FILE* f = nullptr;
  ~PngFile() {
    if (f) std::fclose(f);
  }
};

GreyImage LoadPng(const std::string& path) {
  PngFile file;
  file.f = std::fopen(path.c_str(), "rb");
  if (!file.f) Fail(path, std::string("cannot open: ") + std::strerror(errno));
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) Fail(path, "PNG: out of memory");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    Fail(path, "PNG: out of memory");
  }
  GreyImage img;
  std::vector<uint8_t> rgba;  // the image (interlaced) or one row
  // libpng reports errors by longjmp; nothing with a destructor is created
  // between here and the end of decoding except the vectors declared above.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    Fail(path, "PNG: corrupt or unsupported image");
  }
  png_init_io(png, file.f);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info);
  const png_uint_32 h = png_get_image_height(png, info);
  const int colour = png_get_color_type(png, info);
  png_set_expand(png);  // palette, low-bit grey, tRNS -> 8-bit (+ alpha)
  png_set_strip_16(png);
  if (colour == PNG_COLOR_TYPE_GRAY || colour == PNG_COLOR_TYPE_GRAY_ALPHA)
    png_set_gray_to_rgb(png);
  png_set_add_alpha(png, 0xFF, PNG_FILLER_AFTER);
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const size_t n = static_cast<size_t>(w) * h;
  if (png_get_rowbytes(png, info) != static_cast<size_t>(w) * 4u) {
    png_destroy_read_struct(&png, &info, nullptr);
    Fail(path, "PNG: unexpected row layout");
  }
  // A header may claim any size: the cells grow only as rows really
  // decode, and an interlaced image, which needs all of its rows at once,
  // is limited before memory is taken for it.
  if (n > kMaxImageCells || (passes > 1 && n > kMaxInterlacedPngCells)) {
    png_destroy_read_struct(&png, &info, nullptr);
    Fail(path, "PNG: image too large (" + std::to_string(w) + " x " + std::to_string(h) +
                   (passes > 1 ? ", interlaced)" : ")"));
  }
  auto keep_row = [&img, w](const uint8_t* row) {
    for (png_uint_32 x = 0; x < w; x++) {
      const unsigned sum = row[4 * x] + row[4 * x + 1] + row[4 * x + 2];
      img.grey.push_back(static_cast<uint8_t>(sum / 3u));  // map_server truncates too
      img.alpha.push_back(row[4 * x + 3]);
    }
  };
  if (passes > 1) {
    rgba.resize(n * 4u);
    for (int pass = 0; pass < passes; pass++) {
      for (png_uint_32 y = 0; y < h; y++)
        png_read_row(png, rgba.data() + static_cast<size_t>(y) * w * 4u, nullptr);
    }
    for (png_uint_32 y = 0; y < h; y++) keep_row(rgba.data() + static_cast<size_t>(y) * w * 4u);
  } else {
    rgba.resize(static_cast<size_t>(w) * 4u);
    for (png_uint_32 y = 0; y < h; y++) {
      png_read_row(png, rgba.data(), nullptr);
      keep_row(rgba.data());
    }
  }
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  return img;
}

enum class Mode { kTrinary, kScale, kRaw };

std::string DirOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

double NumberField(const YAML::Node& doc, const std::string& file, const char* key,
                   const double* fallback) {
  const YAML::Node n = doc[key];
  if (!n) {
    if (fallback) return *fallback;
    Fail(file, std::string("missing field '") + key + "'");
  }
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(file, std::string("field '") + key + "' is not a number");
  }
}

void WriteAtomically(const std::string& path, const std::string& data) {
  const io::IoError e = io::WriteFileAtomically(path, data);
  if (!e.ok()) throw MapError(e.message);
}

std::string FormatDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

GreyImage LoadImage8(const std::string& path) {
  static const unsigned char kPngSig[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  RequireRegularFile(path, "an image");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) Fail(path, std::string("cannot open image: ") + std::strerror(errno));
    unsigned char sig[8] = {};
    probe.read(reinterpret_cast<char*>(sig), 8);
    if (probe.gcount() == 8 && std::memcmp(sig, kPngSig, 8) == 0) return LoadPng(path);
  }
  const std::string data = ReadWholeFile(path);
  if (data.size() < 3 || data[0] != 'P' || (data[1] != '5' && data[1] != '2'))
    Fail(path, "image is neither PGM (P5/P2) nor PNG");
  return LoadPgm(path, data);
}

MapImage LoadMapYaml(const std::string& yaml_path) {
  RequireRegularFile(yaml_path, "a map YAML file");
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(yaml_path);
  } catch (const YAML::BadFile&) {
    Fail(yaml_path, "cannot open");
  } catch (const YAML::Exception& e) {
    Fail(yaml_path, std::string("YAML syntax: ") + e.what());
  }
  if (!doc.IsMap()) Fail(yaml_path, "not a YAML mapping");

  MapImage m;
  if (!doc["image"]) Fail(yaml_path, "missing field 'image'");
  std::string image;
  try {
    image = doc["image"].as<std::string>();
  } catch (const YAML::Exception&) {
    Fail(yaml_path, "field 'image' is not a string");
  }
  if (image.empty()) Fail(yaml_path, "field 'image' is empty");

  m.resolution_m = NumberField(doc, yaml_path, "resolution", nullptr);
  if (!(m.resolution_m > 0) || !std::isfinite(m.resolution_m))
    Fail(yaml_path, "field 'resolution' must be > 0");

  const YAML::Node origin = doc["origin"];
  if (!origin) Fail(yaml_path, "missing field 'origin'");
  if (!origin.IsSequence() || origin.size() != 3)
    Fail(yaml_path, "field 'origin' must be [x, y, yaw]");
  try {
    m.origin_x_m = origin[0].as<double>();
    m.origin_y_m = origin[1].as<double>();
    m.origin_yaw_rad = origin[2].as<double>();
  } catch (const YAML::Exception&) {
    Fail(yaml_path, "field 'origin' must hold three numbers");
  }
  if (!std::isfinite(m.origin_x_m) || !std::isfinite(m.origin_y_m) ||
      !std::isfinite(m.origin_yaw_rad))
    Fail(yaml_path, "field 'origin' must hold three finite numbers");

  bool negate = false;
  if (const YAML::Node n = doc["negate"]) {
    try {
      negate = n.as<int>() != 0;
    } catch (const YAML::Exception&) {
      try {
        negate = n.as<bool>();
      } catch (const YAML::Exception&) {
        Fail(yaml_path, "field 'negate' must be 0, 1, true or false");
      }
    }
  }
  static const double kOccDefault = 0.65, kFreeDefault = 0.196;
  const double occ_th = NumberField(doc, yaml_path, "occupied_thresh", &kOccDefault);
  const double free_th = NumberField(doc, yaml_path, "free_thresh", &kFreeDefault);
  if (!(occ_th >= 0 && occ_th <= 1)) Fail(yaml_path, "field 'occupied_thresh' must be in [0, 1]");
  if (!(free_th >= 0 && free_th <= 1)) Fail(yaml_path, "field 'free_thresh' must be in [0, 1]");
  if (free_th > occ_th) Fail(yaml_path, "field 'free_thresh' exceeds 'occupied_thresh'");

  Mode mode = Mode::kTrinary;
  if (const YAML::Node n = doc["mode"]) {
    std::string s;
    try {
      s = n.as<std::string>();
    } catch (const YAML::Exception&) {
      Fail(yaml_path, "field 'mode' is not a string");
    }
    if (s == "trinary")
      mode = Mode::kTrinary;
    else if (s == "scale")
      mode = Mode::kScale;
    else if (s == "raw")
      mode = Mode::kRaw;
    else
      Fail(yaml_path, "field 'mode' is '" + s + "' (trinary, scale or raw)");
  }

  const std::string image_path = image[0] == '/' ? image : DirOf(yaml_path) + image;
  GreyImage img;
  try {
    img = LoadImage8(image_path);
  } catch (const MapError& e) {
    Fail(yaml_path, std::string("field 'image': ") + e.what());
  }

  m.width = img.width;
  m.height = img.height;
  m.cells.resize(static_cast<size_t>(m.width) * static_cast<size_t>(m.height));
  for (int row = 0; row < img.height; row++) {
    const int iy = img.height - 1 - row;  // image row 0 is the map's top row
    for (int ix = 0; ix < img.width; ix++) {
      const size_t src = static_cast<size_t>(row) * img.width + ix;
      const int v = negate ? 255 - img.grey[src] : img.grey[src];
      uint8_t cell;
      if (mode == Mode::kRaw) {
        cell = static_cast<uint8_t>(v);
      } else {
        const double p = (255 - v) / 255.0;
        if (p > occ_th) {
          cell = kMapOccupied;
        } else if (p < free_th) {
          cell = kMapFree;
        } else if (mode == Mode::kTrinary || img.alpha[src] < 255) {
          cell = kMapUnknown;
        } else {
          const double ratio = occ_th > free_th ? (p - free_th) / (occ_th - free_th) : 0.0;
          cell = static_cast<uint8_t>(1 + static_cast<int>(98 * ratio));
        }
      }
      m.cells[static_cast<size_t>(iy) * m.width + ix] = cell;
    }
  }
  return m;
}

void SaveMapYaml(const std::string& yaml_path, const MapImage& m) {
  if (m.width <= 0 || m.height <= 0)
    Fail(yaml_path, "map to save has no cells (width/height <= 0)");
  if (m.cells.size() != static_cast<size_t>(m.width) * static_cast<size_t>(m.height))
    Fail(yaml_path, "map to save: cells.size() != width * height");
  if (!(m.resolution_m > 0)) Fail(yaml_path, "map to save: resolution must be > 0");

  std::string stem = yaml_path;
  const size_t slash = stem.find_last_of('/');
  const size_t dot = stem.find_last_of('.');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) stem.resize(dot);
  const std::string pgm_path = stem + ".pgm";
  const std::string pgm_name = pgm_path.substr(
      pgm_path.find_last_of('/') == std::string::npos ? 0 : pgm_path.find_last_of('/') + 1);

  std::string pgm =
      "P5\n# khep map\n" + std::to_string(m.width) + " " + std::to_string(m.height) + "\n255\n";
  const size_t header = pgm.size();
  pgm.resize(header + m.cells.size());
  for (int row = 0; row < m.height; row++) {
    const int iy = m.height - 1 - row;
    for (int ix = 0; ix < m.width; ix++) {
      const uint8_t c = m.cells[static_cast<size_t>(iy) * m.width + ix];
      uint8_t px;
      if (c == kMapUnknown || c > 100)
        px = 205;
      else if (c >= 65)
        px = 0;
      else if (c <= 19)
        px = 254;
      else
        px = 205;
      pgm[header + static_cast<size_t>(row) * m.width + ix] = static_cast<char>(px);
    }
  }

  std::string yaml = "image: " + pgm_name + "\n" + "resolution: " + FormatDouble(m.resolution_m) +
                     "\n" + "origin: [" + FormatDouble(m.origin_x_m) + ", " +
                     FormatDouble(m.origin_y_m) + ", " + FormatDouble(m.origin_yaw_rad) + "]\n" +
                     "negate: 0\n"
                     "occupied_thresh: 0.65\n"
                     "free_thresh: 0.196\n"
                     "mode: trinary\n";
  // The image first: the YAML that names it appears only once it is complete.
  WriteAtomically(pgm_path, pgm);
  WriteAtomically(yaml_path, yaml);
}

}  // namespace khep::mapping
