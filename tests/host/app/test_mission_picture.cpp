// The mission picture's renderer (host/app/mission_picture.hpp) on a
// hand-made picture: pixel colours at the nest and the start where the SVG
// says they are, the SVG's elements and metre coordinates, the same bytes
// twice, a picture with no map and no simulator, a bounded track, and a
// failed write that names its file.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "khep/app/mission_picture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep;

// A 1.0 x 0.8 m box at 1 cm a cell, walls 2 cells thick on its border.
mapping::MapImage BoxMap() {
  mapping::MapImage m;
  m.width = 100;
  m.height = 80;
  m.resolution_m = 0.01;
  m.cells.assign(static_cast<size_t>(m.width) * m.height, mapping::kMapFree);
  for (int iy = 0; iy < m.height; iy++) {
    for (int ix = 0; ix < m.width; ix++) {
      if (ix < 2 || iy < 2 || ix >= m.width - 2 || iy >= m.height - 2)
        m.cells[static_cast<size_t>(iy) * m.width + ix] = mapping::kMapOccupied;
    }
  }
  return m;
}

app::MissionPicture BoxPicture() {
  app::MissionPicture p;
  p.world = "box";
  p.mode = "localise, start known";
  p.seed = "7";
  p.mission_time_s = 60;
  p.known_map = BoxMap();
  p.has_start = true;
  p.start_x_m = 0.7;
  p.start_y_m = 0.5;
  p.start_theta_rad = 0;
  p.has_nest = true;
  p.nest_x_m = 0.3;
  p.nest_y_m = 0.3;
  p.nest_radius_m = 0.1;
  p.has_truth = true;
  p.has_mission = true;
  p.food_delivered = 1;
  for (int i = 0; i <= 40; i++) {
    const double x = 0.3 + 0.01 * i;
    p.true_track.push_back({x, 0.3 + 0.005 * i});
    p.estimate_track.push_back({x + 0.004, 0.3 + 0.005 * i});
  }
  p.lamps.push_back({0.8, 0.2, true});
  p.lamps.push_back({0.2, 0.65, false});
  p.sites.push_back({0.81, 0.21, true});
  app::PictureDropOff d;
  d.t_s = 42.5;
  d.est_x_m = 0.302;
  d.est_y_m = 0.301;
  d.est_nest_error_m = 0.0022;
  d.has_truth = true;
  d.true_x_m = 0.33;
  d.true_y_m = 0.34;  // 50 mm from the nest centre
  p.drop_offs.push_back(d);
  return p;
}

// The number after `key="` in text; NAN when absent.
double Attr(const std::string& text, const std::string& key) {
  const size_t at = text.find(key + "=\"");
  if (at == std::string::npos) return NAN;
  return std::strtod(text.c_str() + at + key.size() + 2, nullptr);
}

struct MapView {
  double left, top, ppm, x_min, y_max;
};

MapView ViewOf(const std::string& svg) {
  const std::string map = svg.substr(svg.find("<g id=\"map\""));
  return {Attr(map, "data-left-px"), Attr(map, "data-top-px"), Attr(map, "data-px-per-m"),
          Attr(map, "data-x-min-m"), Attr(map, "data-y-max-m")};
}

const uint8_t* PixelAt(const app::RgbPicture& r, double x_px, double y_px) {
  const int x = static_cast<int>(std::floor(x_px)), y = static_cast<int>(std::floor(y_px));
  return &r.rgb[(static_cast<size_t>(y) * r.width + x) * 3];
}

bool IsColour(const uint8_t* p, uint32_t rgb) {
  return p[0] == ((rgb >> 16) & 0xff) && p[1] == ((rgb >> 8) & 0xff) && p[2] == (rgb & 0xff);
}

void test_nest_and_start_pixels_where_the_svg_puts_them(void** state) {
  (void)state;
  const app::MissionPicture pic = BoxPicture();
  const std::string svg = app::MissionSvg(pic);
  const app::RgbPicture r = app::MissionRaster(pic);
  // Same size in both.
  assert_int_equal(static_cast<int>(Attr(svg, "width")), r.width);
  assert_int_equal(static_cast<int>(Attr(svg, "height")), r.height);
  assert_int_equal(r.rgb.size(), static_cast<size_t>(r.width) * r.height * 3);
  const MapView v = ViewOf(svg);
  assert_float_equal(v.ppm, 400.0, 1e-9);  // 4 px a centimetre
  auto px = [&](double x_m) { return v.left + (x_m - v.x_min) * v.ppm; };
  auto py = [&](double y_m) { return v.top + (v.y_max - y_m) * v.ppm; };
  // The nest ring (#1f77b4, 2 px) 10 cm left of its centre, on the ring.
  assert_true(IsColour(PixelAt(r, px(0.2), py(0.3)), 0x1f77b4));
  // Inside the ring, away from everything else: the free floor.
  assert_true(IsColour(PixelAt(r, px(0.25), py(0.23)), 0xffffff));
  // The start triangle's fill (#ffbb78) at its centre.
  assert_true(IsColour(PixelAt(r, px(0.7), py(0.5)), 0xffbb78));
  // A wall cell (#3c3c3c), and the SVG's nest circle at the same pixels.
  assert_true(IsColour(PixelAt(r, px(0.005), py(0.4)), 0x3c3c3c));
  const std::string nest = svg.substr(svg.find("<g id=\"nest\""));
  assert_float_equal(Attr(nest, "data-x-m"), 0.3, 1e-9);
  assert_float_equal(Attr(nest, "data-radius-m"), 0.1, 1e-9);
  assert_float_equal(Attr(nest, "cx"), px(0.3), 0.01);
  assert_float_equal(Attr(nest, "cy"), py(0.3), 0.01);
  assert_float_equal(Attr(nest, "r"), 40.0, 0.01);
}

void test_svg_names_tracks_drop_offs_and_legend(void** state) {
  (void)state;
  const std::string svg = app::MissionSvg(BoxPicture());
  const MapView v = ViewOf(svg);
  // The estimated track's first point.
  const std::string est = svg.substr(svg.find("<polyline id=\"estimate_track\""));
  const size_t pts = est.find("points=\"");
  assert_true(pts != std::string::npos);
  double x = 0, y = 0;
  assert_int_equal(std::sscanf(est.c_str() + pts + 8, "%lf,%lf", &x, &y), 2);
  assert_float_equal(x, v.left + 0.304 * v.ppm, 0.01);
  assert_float_equal(y, v.top + (v.y_max - 0.3) * v.ppm, 0.01);
  assert_non_null(std::strstr(svg.c_str(), "<polyline id=\"true_track\""));
  // The drop-off: both positions in metres and its true nest error in mm.
  const std::string d = svg.substr(svg.find("<g class=\"dropoff\""));
  assert_float_equal(Attr(d, "data-est-x-m"), 0.302, 1e-9);
  assert_float_equal(Attr(d, "data-true-y-m"), 0.34, 1e-9);
  assert_float_equal(Attr(d, "data-error-mm"), 50.0, 0.05);
  // Title, legend names from the palette, scale bar, the error table.
  assert_non_null(std::strstr(svg.c_str(),
                              ">box: localise, start known, seed 7, 60.0 s mission "
                              "time</text>"));
  assert_non_null(std::strstr(svg.c_str(), ">true track (khep-sim)</text>"));
  assert_non_null(std::strstr(svg.c_str(), ">estimated track (khepd)</text>"));
  assert_non_null(std::strstr(svg.c_str(), ">nest (drop-off bound)</text>"));
  assert_non_null(std::strstr(svg.c_str(), "class=\"scale_bar\" data-length-m=\"0.2500\""));
  assert_non_null(std::strstr(svg.c_str(), ">drop-offs: nest error, mm</text>"));
  assert_non_null(std::strstr(svg.c_str(), "> 1    42.5   50.0    2.2</text>"));
  assert_non_null(std::strstr(svg.c_str(), "class=\"lamp_picked\""));
  assert_non_null(std::strstr(svg.c_str(), "class=\"site_collected\""));
}

void test_same_picture_same_bytes(void** state) {
  (void)state;
  const app::MissionPicture pic = BoxPicture();
  assert_true(app::MissionSvg(pic) == app::MissionSvg(pic));
  assert_true(app::MissionRaster(pic).rgb == app::MissionRaster(pic).rgb);
}

std::string TempDir() {
  char tmpl[] = "/tmp/khep-picture-XXXXXX";
  assert_non_null(mkdtemp(tmpl));
  return tmpl;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

uint32_t Be32(const std::string& s, size_t at) {
  return (static_cast<uint32_t>(static_cast<uint8_t>(s[at])) << 24) |
         (static_cast<uint32_t>(static_cast<uint8_t>(s[at + 1])) << 16) |
         (static_cast<uint32_t>(static_cast<uint8_t>(s[at + 2])) << 8) |
         static_cast<uint32_t>(static_cast<uint8_t>(s[at + 3]));
}

// No world, no map, no simulator: an estimated track alone still makes a
// picture, on a view that fits the track.
void test_no_map_no_simulator(void** state) {
  (void)state;
  app::MissionPicture pic;
  pic.mode = "dead-reckoning, start known";
  pic.mission_time_s = 3;
  for (int i = 0; i < 100; i++) pic.estimate_track.push_back({0.002 * i, 0.001 * i});
  const std::string dir = TempDir();
  std::string error;
  assert_true(app::WriteMissionPicture(dir, pic, &error));
  const std::string png = ReadFile(dir + "/mission.png");
  const std::string svg = ReadFile(dir + "/mission.svg");
  assert_true(png.size() > 24 && png.compare(1, 3, "PNG") == 0);
  const app::RgbPicture r = app::MissionRaster(pic);
  assert_int_equal(Be32(png, 16), r.width);  // IHDR
  assert_int_equal(Be32(png, 20), r.height);
  assert_non_null(std::strstr(svg.c_str(), "khepd run (no world): dead-reckoning"));
  assert_non_null(std::strstr(svg.c_str(), "<polyline id=\"estimate_track\""));
  assert_null(std::strstr(svg.c_str(), "id=\"wall\""));
  assert_null(std::strstr(svg.c_str(), "id=\"nest\""));
  assert_null(std::strstr(svg.c_str(), "true track"));
  // The track's far end is inside the map view.
  const MapView v = ViewOf(svg);
  const double x_end = v.left + (0.198 - v.x_min) * v.ppm;
  assert_true(x_end > v.left && x_end < v.left + Attr(svg, "width"));
  std::remove((dir + "/mission.png").c_str());
  std::remove((dir + "/mission.svg").c_str());
  rmdir(dir.c_str());
}

// A directory where mission.svg goes: the rename fails and the message
// names the file; the PNG beside it is whole.
void test_write_failure_names_the_file(void** state) {
  (void)state;
  const std::string dir = TempDir();
  assert_int_equal(mkdir((dir + "/mission.svg").c_str(), 0755), 0);
  std::string error;
  assert_false(app::WriteMissionPicture(dir, BoxPicture(), &error));
  assert_non_null(std::strstr(error.c_str(), (dir + "/mission.svg").c_str()));
  assert_non_null(std::strstr(error.c_str(), "rename"));
  struct stat st;
  assert_int_equal(stat((dir + "/mission.png").c_str(), &st), 0);
  rmdir((dir + "/mission.svg").c_str());
  std::remove((dir + "/mission.png").c_str());
  rmdir(dir.c_str());
}

// A track of a million poses keeps at most kMaxPoints (+ the newest), its
// first and newest points, and points spread over its whole length.
void test_track_stays_bounded(void** state) {
  (void)state;
  app::PictureTrack t;
  const int n = 1000000;
  for (int i = 0; i < n; i++) {
    const double a = i * 1e-4;
    t.Add(std::cos(a) * (0.2 + 1e-7 * i), std::sin(a) * (0.2 + 1e-7 * i));
  }
  const std::vector<app::PicturePoint> p = t.Points();
  assert_true(p.size() <= app::PictureTrack::kMaxPoints + 1);
  assert_true(p.size() > app::PictureTrack::kMaxPoints / 4);
  assert_float_equal(p.front().x_m, 0.2, 1e-12);
  const double a = (n - 1) * 1e-4, r = 0.2 + 1e-7 * (n - 1);
  assert_float_equal(p.back().x_m, std::cos(a) * r, 1e-12);
  assert_float_equal(p.back().y_m, std::sin(a) * r, 1e-12);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_nest_and_start_pixels_where_the_svg_puts_them),
      cmocka_unit_test(test_svg_names_tracks_drop_offs_and_legend),
      cmocka_unit_test(test_same_picture_same_bytes),
      cmocka_unit_test(test_no_map_no_simulator),
      cmocka_unit_test(test_write_failure_names_the_file),
      cmocka_unit_test(test_track_stays_bounded),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
