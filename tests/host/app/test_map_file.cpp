// host/app map_file: a map file in place of the world's map. The stored
// text round-trips bit for bit, a big map keeps only its digest and is
// refused when its file changed, damaged texts are refused by name, and the
// checks against the world (start, nest, free cells, rotation) name the
// file and what is wrong.
#include <stdlib.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "khep/app/khepd_config.hpp"
#include "khep/app/map_file.hpp"
#include "khep/app/world_info.hpp"
#include "khep/mapping/map_io.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::app::Config;
using khep::app::ConfigError;
using khep::app::WorldInfo;
using khep::mapping::MapImage;

// 0.4 x 0.3 m at 5 mm, origin (-0.02, 0.015): free inside a one-cell
// wall with a gap, unknown in a patch and beyond the right wall, one cell of
// map_server scale value 40.
MapImage BuiltMap() {
  MapImage m;
  m.width = 80;
  m.height = 60;
  m.resolution_m = 0.005;
  m.origin_x_m = -0.02;
  m.origin_y_m = 0.015;
  m.cells.assign(80 * 60, 0);
  for (int y = 0; y < 60; y++) {
    for (int x = 0; x < 80; x++) {
      uint8_t& c = m.cells[static_cast<size_t>(y) * 80 + x];
      if (x == 0 || y == 0 || y == 59 || x == 70) c = 100;
      if (x == 70 && y > 20 && y < 24) c = 0;  // a gap the IR missed
      if (x > 70) c = 255;
      if (x > 30 && x < 40 && y > 30 && y < 40) c = 255;  // unexplored floor
    }
  }
  m.cells[10 * 80 + 10] = 40;
  return m;
}

WorldInfo World() {
  WorldInfo w;
  w.path = "/worlds/test.yaml";
  w.name = "test";
  w.has_map = true;
  w.map_path = "/worlds/maps/test.yaml";
  w.start_x_m = 0.1;
  w.start_y_m = 0.1;
  w.nest_x_m = 0.16;  // on the unknown patch (cells 36, 35)
  w.nest_y_m = 0.195;
  return w;
}

std::string TempDir() {
  char tmpl[] = "/tmp/khep-map-file-XXXXXX";
  assert_non_null(mkdtemp(tmpl));
  return tmpl;
}

// The ConfigError text of f(), or "" when it does not throw.
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool Has(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

void test_stored_text_round_trips(void** state) {
  (void)state;
  const MapImage m = BuiltMap();
  const std::string text = khep::app::StoredMapText(m);
  assert_true(khep::app::StoredMapHasCells(text));
  assert_true(text.size() < 2000);
  Config c;
  c.map_path = "/nowhere/map.yaml";  // not read: the cells are in the text
  c.map_stored = text;
  WorldInfo w = World();
  khep::app::UseMapFile(c, &w);
  assert_true(w.map_from_file);
  assert_string_equal(w.map_path.c_str(), "/nowhere/map.yaml");
  assert_int_equal(w.map.width, 80);
  assert_int_equal(w.map.height, 60);
  assert_true(w.map.resolution_m == 0.005 && w.map.origin_x_m == -0.02 &&
              w.map.origin_y_m == 0.015);
  assert_true(w.map.cells == m.cells);
  assert_int_equal(khep::app::MapDigest(w.map), khep::app::MapDigest(m));
  // The world's start and nest stay.
  assert_true(w.start_x_m == 0.1 && w.nest_x_m == 0.16);
}

void test_big_map_keeps_its_digest(void** state) {
  (void)state;
  const std::string dir = TempDir();
  const std::string yaml = dir + "/map.yaml";
  MapImage m = BuiltMap();
  m.cells[10 * 80 + 10] = 0;  // trinary, as a saved map reads back
  khep::mapping::SaveMapYaml(yaml, m);
  Config c;
  c.map_path = yaml;
  c.map_stored = khep::app::StoredMapText(m, 200);
  assert_false(khep::app::StoredMapHasCells(c.map_stored));
  WorldInfo w = World();
  khep::app::UseMapFile(c, &w);  // the file is the same map
  assert_true(w.map.cells == m.cells);
  // One cell changed: refused, both digests named.
  m.cells[20 * 80 + 20] = 100;
  khep::mapping::SaveMapYaml(yaml, m);
  WorldInfo w2 = World();
  const std::string e = ErrorOf([&] { khep::app::UseMapFile(c, &w2); });
  assert_true(Has(e, yaml.c_str()) && Has(e, "changed since the run") && Has(e, "CRC-32"));
  assert_false(w2.map_from_file);
  std::remove(yaml.c_str());
  std::remove((dir + "/map.pgm").c_str());
  rmdir(dir.c_str());
}

void test_damaged_text_is_refused(void** state) {
  (void)state;
  const std::string good = khep::app::StoredMapText(BuiltMap());
  Config c;
  c.map_path = "/x/map.yaml";
  for (const std::string& bad :
       {std::string("khep-map/2 80 60"), good.substr(0, good.size() - 3),
        good.substr(0, 30) + "7" + good.substr(31), good + "f1", std::string("khep-map/1 1")}) {
    c.map_stored = bad;
    WorldInfo w = World();
    const std::string e = ErrorOf([&] { khep::app::UseMapFile(c, &w); });
    assert_true(Has(e, "/x/map.yaml (navigation.map_stored)"));
    assert_false(w.map_from_file);
  }
}

void test_world_points_must_be_on_the_floor(void** state) {
  (void)state;
  Config c;
  c.map_path = "/m/map.yaml";
  c.map_stored = khep::app::StoredMapText(BuiltMap());
  WorldInfo w = World();
  w.start_x_m = 0.33;  // x cell 70: the wall
  std::string e = ErrorOf([&] { khep::app::UseMapFile(c, &w); });
  assert_true(
      Has(e, "/m/map.yaml: the world's start pose (0.330, 0.100) m is on an occupied cell"));
  w = World();
  w.nest_x_m = 0.5;  // beyond x 0.38 m
  e = ErrorOf([&] { khep::app::UseMapFile(c, &w); });
  assert_true(Has(e,
                  "nest centre (0.500, 0.195) m lies outside the map, which covers x -0.020 "
                  "to 0.380 m, y 0.015 to 0.315 m"));
  w = World();
  w.path.clear();
  e = ErrorOf([&] { khep::app::UseMapFile(c, &w); });
  assert_true(Has(e, "needs a world"));
  MapImage none = BuiltMap();
  for (uint8_t& v : none.cells) v = v == 0 ? 255 : v;
  c.map_stored = khep::app::StoredMapText(none);
  w = World();
  e = ErrorOf([&] { khep::app::UseMapFile(c, &w); });
  assert_true(Has(e, "no free cell"));
  MapImage huge;
  huge.width = 1001;
  huge.height = 1000;
  huge.resolution_m = 0.005;
  huge.cells.assign(1001 * 1000, 0);
  c.map_stored = khep::app::StoredMapText(huge, 10);  // its digest, so the file is read
  const std::string dir = TempDir();
  c.map_path = dir + "/huge.yaml";
  khep::mapping::SaveMapYaml(c.map_path, huge);
  w = World();
  e = ErrorOf([&] { khep::app::UseMapFile(c, &w); });
  assert_true(Has(e, "huge.yaml (navigation.map_stored): size 1001 x 1000 cells"));  // a log's
  Config run;
  run.map_path = c.map_path;
  e = ErrorOf([&] { khep::app::StoreMapFile(&run); });
  assert_true(Has(e, "huge.yaml: 1001 x 1000 cells, over the 1000000 khepd localises on"));
  std::remove(c.map_path.c_str());
  std::remove((dir + "/huge.pgm").c_str());
  rmdir(dir.c_str());
  c.map_path = "/m/map.yaml";
  MapImage turned = BuiltMap();
  turned.origin_yaw_rad = 0.5;
  c.map_stored = khep::app::StoredMapText(turned);
  e = ErrorOf([&] { khep::app::UseMapFile(c, &w); });
  assert_true(Has(e, "field 'origin': yaw 0.500 rad"));
  // No map named: the world's stays.
  Config plain;
  w = World();
  khep::app::UseMapFile(plain, &w);
  assert_false(w.map_from_file);
}

void test_missing_file_is_named(void** state) {
  (void)state;
  Config c;
  c.map_path = "/no/such/map.yaml";
  const std::string e = ErrorOf([&] { khep::app::StoreMapFile(&c); });
  assert_true(Has(e, "--map: /no/such/map.yaml: cannot open"));
}

void test_config_keeps_map_fields(void** state) {
  (void)state;
  Config c;
  khep::app::ResolveDefaults(&c);
  c.map_path = "/a b/map.yaml";
  c.map_stored = khep::app::StoredMapText(BuiltMap());
  Config back;
  khep::app::LoadConfigText(c.ToYaml(), "stored", &back);
  assert_string_equal(back.map_path.c_str(), c.map_path.c_str());
  assert_true(back.map_stored == c.map_stored);
  // A config file naming a map drops the stored copy: its file is read.
  khep::app::LoadConfigText("navigation:\n  map: other.yaml\n", "cfg", &back);
  assert_string_equal(back.map_path.c_str(), "other.yaml");
  assert_true(back.map_stored.empty());
  const std::string e = ErrorOf(
      [&] { khep::app::LoadConfigText("navigation:\n  map_stored: x\n", "cfg.yaml", &back); });
  assert_true(Has(e, "cfg.yaml: field 'navigation.map_stored'"));
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_stored_text_round_trips),
      cmocka_unit_test(test_big_map_keeps_its_digest),
      cmocka_unit_test(test_damaged_text_is_refused),
      cmocka_unit_test(test_world_points_must_be_on_the_floor),
      cmocka_unit_test(test_missing_file_is_named),
      cmocka_unit_test(test_config_keeps_map_fields),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
