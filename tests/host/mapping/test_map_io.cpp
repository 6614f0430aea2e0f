// host/mapping map files: map_server YAML + PGM/PNG decoding (negate, origin,
// modes, thresholds), error messages naming file and field, atomic save and
// round trips, PNG rendering.
#include <dirent.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "khep/mapping/map_io.hpp"
#include "khep/mapping/png_render.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::mapping::kMapFree;
using khep::mapping::kMapOccupied;
using khep::mapping::kMapUnknown;
using khep::mapping::LoadMapYaml;
using khep::mapping::MapError;
using khep::mapping::MapImage;
using khep::mapping::SaveMapYaml;

const char* kFixture = "host/mapping/fixtures/negate_origin.yaml";

struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/khep_map_io_XXXXXX";
    const char* p = mkdtemp(tmpl);
    if (!p) fail_msg("mkdtemp failed");
    path = p;
  }
  ~TempDir() {
    if (DIR* d = opendir(path.c_str())) {
      while (dirent* e = readdir(d)) {
        const std::string n = e->d_name;
        if (n != "." && n != "..") unlink((path + "/" + n).c_str());
      }
      closedir(d);
    }
    rmdir(path.c_str());
  }
  std::string operator/(const std::string& name) const { return path + "/" + name; }
  std::vector<std::string> Files() const {
    std::vector<std::string> v;
    if (DIR* d = opendir(path.c_str())) {
      while (dirent* e = readdir(d)) {
        const std::string n = e->d_name;
        if (n != "." && n != "..") v.push_back(n);
      }
      closedir(d);
    }
    return v;
  }
};

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

std::string AbsFixturePgm() {
  char buf[4096];
  if (!getcwd(buf, sizeof buf)) fail_msg("getcwd");
  return std::string(buf) + "/host/mapping/fixtures/negate_origin.pgm";
}

// Expect LoadMapYaml to throw MapError whose message contains both strings.
void ExpectError(const std::string& yaml, const char* a, const char* b) {
  try {
    LoadMapYaml(yaml);
  } catch (const MapError& e) {
    const std::string w = e.what();
    if (w.find(a) == std::string::npos || w.find(b) == std::string::npos)
      fail_msg("message '%s' lacks '%s' or '%s'", w.c_str(), a, b);
    return;
  }
  fail_msg("no MapError for %s", yaml.c_str());
}

void test_negate_origin_fixture_decodes_by_hand(void** state) {
  (void)state;
  const MapImage m = LoadMapYaml(kFixture);
  assert_int_equal(m.width, 4);
  assert_int_equal(m.height, 3);
  assert_true(std::fabs(m.resolution_m - 0.05) < 1e-12);
  assert_true(std::fabs(m.origin_x_m + 1.5) < 1e-12);
  assert_true(std::fabs(m.origin_y_m - 2.0) < 1e-12);
  // negate: occupancy = pixel / 255. Image row 0 is the map's top row (iy 2).
  const uint8_t want[3][4] = {
      {kMapOccupied, kMapOccupied, kMapFree, kMapFree},     // iy 0: 255 255 0 0
      {kMapOccupied, kMapFree, kMapOccupied, kMapUnknown},  // iy 1: 250 5 200 60
      {kMapFree, kMapOccupied, kMapUnknown, kMapFree}};     // iy 2: 0 255 128 10
  for (int iy = 0; iy < 3; iy++)
    for (int ix = 0; ix < 4; ix++) assert_int_equal(m.at(ix, iy), want[iy][ix]);
  assert_int_equal(m.at(-1, 0), kMapUnknown);
  assert_int_equal(m.at(4, 0), kMapUnknown);
  assert_int_equal(m.at(0, 3), kMapUnknown);
}

void test_modes_scale_and_raw(void** state) {
  (void)state;
  TempDir dir;
  const std::string img = AbsFixturePgm();
  WriteFile(dir / "scale.yaml", "image: " + img +
                                    "\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
                                    "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n");
  const MapImage s = LoadMapYaml(dir / "scale.yaml");
  // negate 0: p = (255 - pixel) / 255. Pixel 128 -> p = 0.498 -> scaled:
  // 1 + 98 (0.498 - 0.196) / (0.65 - 0.196) = 66.2 -> 66; pixel 200 -> p =
  // 0.2157 -> 1 + 98 * 0.0433 = 5.2 -> 5.
  assert_int_equal(s.at(2, 2), 66);
  assert_int_equal(s.at(2, 1), 5);
  assert_int_equal(s.at(0, 2), kMapOccupied);  // pixel 0 -> p = 1
  assert_int_equal(s.at(1, 2), kMapFree);      // pixel 255 -> p = 0
  WriteFile(dir / "raw.yaml", "image: " + img +
                                  "\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 1\n"
                                  "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: raw\n");
  const MapImage r = LoadMapYaml(dir / "raw.yaml");
  assert_int_equal(r.at(2, 2), 255 - 128);  // raw keeps the (negated) value
  assert_int_equal(r.at(3, 1), 255 - 60);
}

void test_p5_with_comments_and_maxval(void** state) {
  (void)state;
  TempDir dir;
  // maxval 15: values scale to 0..255; a comment between header fields.
  std::string pgm = "P5\n# comment\n3 1\n# another\n15\n";
  pgm += static_cast<char>(0);
  pgm += static_cast<char>(15);
  pgm += static_cast<char>(8);
  WriteFile(dir / "m.pgm", pgm);
  WriteFile(dir / "m.yaml", "image: m.pgm\nresolution: 0.01\norigin: [0.5, -0.25, 0]\n");
  const MapImage m = LoadMapYaml(dir / "m.yaml");
  assert_int_equal(m.width, 3);
  assert_int_equal(m.at(0, 0), kMapOccupied);  // black
  assert_int_equal(m.at(1, 0), kMapFree);      // white
  assert_int_equal(m.at(2, 0), kMapUnknown);   // 8/15 grey -> p = 0.46
}

void test_errors_name_file_and_field(void** state) {
  (void)state;
  TempDir dir;
  const std::string img = AbsFixturePgm();
  WriteFile(dir / "nores.yaml", "image: " + img + "\norigin: [0, 0, 0]\n");
  ExpectError(dir / "nores.yaml", "nores.yaml", "resolution");
  WriteFile(dir / "badorigin.yaml", "image: " + img + "\nresolution: 0.1\norigin: [0, 0]\n");
  ExpectError(dir / "badorigin.yaml", "badorigin.yaml", "origin");
  WriteFile(dir / "mode.yaml",
            "image: " + img + "\nresolution: 0.1\norigin: [0, 0, 0]\nmode: fancy\n");
  ExpectError(dir / "mode.yaml", "mode.yaml", "mode");
  WriteFile(dir / "thr.yaml",
            "image: " + img + "\nresolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: 0.9\n");
  ExpectError(dir / "thr.yaml", "thr.yaml", "free_thresh");
  WriteFile(dir / "noimg.yaml", "image: missing.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  ExpectError(dir / "noimg.yaml", "noimg.yaml", "missing.pgm");
  WriteFile(dir / "short.pgm", "P5\n4 4\n255\nab");
  WriteFile(dir / "short.yaml", "image: short.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  ExpectError(dir / "short.yaml", "short.pgm", "truncated");
  WriteFile(dir / "deep.pgm", "P5\n1 1\n65535\nab");
  WriteFile(dir / "deep.yaml", "image: deep.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  ExpectError(dir / "deep.yaml", "deep.pgm", "maxval");
  ExpectError(dir / "absent.yaml", "absent.yaml", "cannot open");
}

// Peak resident memory of this process so far, in MB.
long PeakRssMb() {
  struct rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

// A PNG chunk: length, type, body, CRC.
std::string PngChunk(const char* type, const std::string& body) {
  auto be32 = [](uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                       static_cast<char>(v >> 8), static_cast<char>(v)};
  };
  const std::string tb = std::string(type, 4) + body;
  const uLong crc = crc32(0, reinterpret_cast<const Bytef*>(tb.data()), tb.size());
  return be32(static_cast<uint32_t>(body.size())) + tb + be32(static_cast<uint32_t>(crc));
}

// Inputs the fuzzer (tests/fuzz/fuzz_map.cpp) reduced to their cause
// (tests/regression/issue_18_map_*): a few bytes must never make the reader
// take the memory a header claims, and every value it returns is finite.
void test_fuzzed_headers_are_refused_cheaply(void** state) {
  (void)state;
  TempDir dir;
  const long rss_before_mb = PeakRssMb();
  WriteFile(dir / "p5.pgm", "P5 20000 20000 255\n");
  WriteFile(dir / "p5.yaml", "image: p5.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  ExpectError(dir / "p5.yaml", "p5.pgm", "raster truncated");
  WriteFile(dir / "p2.pgm", "P2 20000 20000 255\n1 2 3");
  WriteFile(dir / "p2.yaml", "image: p2.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  ExpectError(dir / "p2.yaml", "p2.pgm", "raster truncated");
  // A 100000 x 100000 grey PNG whose data hold one row of zeros.
  std::string ihdr =
      std::string("\x00\x01\x86\xa0\x00\x01\x86\xa0", 8) + '\x08' + std::string(4, '\0');
  std::string row(100001, '\0');
  std::string z(compressBound(row.size()), '\0');
  uLongf z_len = z.size();
  compress(reinterpret_cast<Bytef*>(&z[0]), &z_len, reinterpret_cast<const Bytef*>(row.data()),
           row.size());
  z.resize(z_len);
  WriteFile(dir / "huge.png", std::string("\x89PNG\r\n\x1a\n", 8) + PngChunk("IHDR", ihdr) +
                                  PngChunk("IDAT", z) + PngChunk("IEND", ""));
  WriteFile(dir / "png.yaml", "image: huge.png\nresolution: 0.1\norigin: [0, 0, 0]\n");
  ExpectError(dir / "png.yaml", "huge.png", "too large");
  const long grown_mb = PeakRssMb() - rss_before_mb;
  std::printf("peak RSS grew by %ld MB reading the three headers\n", grown_mb);
  assert_true(grown_mb < 100);

  // Only regular files are read (a folder threw from inside yaml-cpp; a
  // device may never end).
  ExpectError(dir.path, dir.path.c_str(), "is a directory");
  WriteFile(dir / "folder.yaml", "image: .\nresolution: 0.1\norigin: [0, 0, 0]\n");
  ExpectError(dir / "folder.yaml", "field 'image'", "is a directory");
  WriteFile(dir / "zero.yaml", "image: /dev/zero\nresolution: 0.1\norigin: [0, 0, 0]\n");
  ExpectError(dir / "zero.yaml", "/dev/zero", "not a regular file");

  WriteFile(dir / "nan.yaml",
            "image: " + AbsFixturePgm() + "\nresolution: 0.1\norigin: [.nan, 0, 0]\n");
  ExpectError(dir / "nan.yaml", "nan.yaml", "origin");
  WriteFile(dir / "inf.yaml",
            "image: " + AbsFixturePgm() + "\nresolution: 0.1\norigin: [0, 0, -.inf]\n");
  ExpectError(dir / "inf.yaml", "inf.yaml", "origin");
}

void test_save_round_trip_is_atomic(void** state) {
  (void)state;
  TempDir dir;
  MapImage m = LoadMapYaml(kFixture);
  m.origin_yaw_rad = 0.25;
  SaveMapYaml(dir / "out.yaml", m);
  // Only the two files: no temporary left behind.
  std::vector<std::string> files = dir.Files();
  assert_int_equal(files.size(), 2);
  const MapImage r = LoadMapYaml(dir / "out.yaml");
  assert_int_equal(r.width, m.width);
  assert_int_equal(r.height, m.height);
  assert_true(r.cells == m.cells);
  assert_true(std::fabs(r.resolution_m - m.resolution_m) < 1e-12);
  assert_true(std::fabs(r.origin_x_m - m.origin_x_m) < 1e-9);
  assert_true(std::fabs(r.origin_y_m - m.origin_y_m) < 1e-9);
  assert_true(std::fabs(r.origin_yaw_rad - 0.25) < 1e-9);
  // Saving again replaces both files in place.
  m.cells[0] = kMapFree;
  SaveMapYaml(dir / "out.yaml", m);
  assert_int_equal(dir.Files().size(), 2);
  assert_int_equal(LoadMapYaml(dir / "out.yaml").cells[0], kMapFree);
  // A scale value is written thresholded.
  m.cells[1] = 80;
  m.cells[2] = 10;
  m.cells[3] = 40;
  SaveMapYaml(dir / "out.yaml", m);
  const MapImage t = LoadMapYaml(dir / "out.yaml");
  assert_int_equal(t.cells[1], kMapOccupied);
  assert_int_equal(t.cells[2], kMapFree);
  assert_int_equal(t.cells[3], kMapUnknown);
}

void test_save_rejects_bad_map(void** state) {
  (void)state;
  TempDir dir;
  MapImage m;
  m.width = 2;
  m.height = 2;
  m.resolution_m = 0.1;
  m.cells.assign(3, 0);  // wrong size
  bool threw = false;
  try {
    SaveMapYaml(dir / "bad.yaml", m);
  } catch (const MapError& e) {
    threw = std::string(e.what()).find("bad.yaml") != std::string::npos;
  }
  assert_true(threw);
  assert_int_equal(dir.Files().size(), 0);
}

void test_png_render_and_png_map(void** state) {
  (void)state;
  TempDir dir;
  const MapImage m = LoadMapYaml(kFixture);
  khep::mapping::WriteMapPng(dir / "m.png", m);
  const khep::mapping::GreyImage g = khep::mapping::LoadImage8(dir / "m.png");
  assert_int_equal(g.width, 4);
  assert_int_equal(g.height, 3);
  // Top image row = map row iy 2.
  for (int row = 0; row < 3; row++)
    for (int ix = 0; ix < 4; ix++)
      assert_int_equal(g.grey[static_cast<size_t>(row) * 4 + ix],
                       khep::mapping::GreyForCell(m.at(ix, 2 - row)));
  // The rendered PNG is itself a map_server image (negate 0, trinary).
  WriteFile(dir / "png.yaml", "image: m.png\nresolution: 0.05\norigin: [-1.5, 2.0, 0.0]\n");
  const MapImage back = LoadMapYaml(dir / "png.yaml");
  assert_true(back.cells == m.cells);
  // Marks and scaling: a red dot at the centre of cell (1, 1), 4 px per cell.
  khep::mapping::PngMark mk;
  mk.x_m = -1.5 + 1.6 * 0.05;  // pixel x 6.4
  mk.y_m = 2.0 + 1.4 * 0.05;   // pixel y 12 - 5.6 = 6.4
  mk.radius_px = 0;
  khep::mapping::WriteMapPng(dir / "mk.png", m, {mk}, 4);
  const khep::mapping::GreyImage s = khep::mapping::LoadImage8(dir / "mk.png");
  assert_int_equal(s.width, 16);
  assert_int_equal(s.height, 12);
  // (255 + 0 + 0) / 3 = 85 at pixel (6, 6).
  assert_int_equal(s.grey[6 * 16 + 6], 85);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_negate_origin_fixture_decodes_by_hand),
      cmocka_unit_test(test_modes_scale_and_raw),
      cmocka_unit_test(test_p5_with_comments_and_maxval),
      cmocka_unit_test(test_errors_name_file_and_field),
      cmocka_unit_test(test_fuzzed_headers_are_refused_cheaply),
      cmocka_unit_test(test_save_round_trip_is_atomic),
      cmocka_unit_test(test_save_rejects_bad_map),
      cmocka_unit_test(test_png_render_and_png_map),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
