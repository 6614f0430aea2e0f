// `khep-sim --ir-table`, the real binary: one row per distance of the
// hardware sheet's white-wall table, the table column as printed there, the
// noiseless model on it, and the noisy means on it where the readings do
// not clip.

#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

const char* g_sim = nullptr;

std::string Run(const std::string& args) {
  const std::string cmd = std::string(g_sim) + " " + args;
  FILE* p = popen(cmd.c_str(), "r");
  assert_non_null(p);
  std::string out;
  char buf[512];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  assert_int_equal(pclose(p), 0);
  return out;
}

struct Row {
  int table;
  double model, nominal_mean, nominal_sd, robots_mean, robots_sd;
};

std::map<int, Row> Rows(const std::string& out) {
  std::map<int, Row> rows;
  std::stringstream ss(out);
  for (std::string l; std::getline(ss, l);) {
    int d;
    Row r;
    if (std::sscanf(l.c_str(), "%d %d %lf | %lf %lf | %lf %lf", &d, &r.table, &r.model,
                    &r.nominal_mean, &r.nominal_sd, &r.robots_mean, &r.robots_sd) == 7)
      rows[d] = r;
  }
  return rows;
}

void test_ir_table(void** state) {
  (void)state;
  // 100 robots keep it quick under the sanitizers (the figure uses 1000).
  const std::string out = Run("--ir-table --seed 3 --ir-robots 100");
  std::printf("%s", out.c_str());
  const std::map<int, Row> rows = Rows(out);
  const std::map<int, int> sheet = {{8, 1023}, {10, 1000}, {20, 450}, {30, 275},
                                    {40, 190}, {50, 150},  {60, 125}, {70, 110},
                                    {80, 100}, {90, 90},   {100, 80}};
  assert_int_equal(rows.size(), sheet.size());
  for (const auto& [d, value] : sheet) {
    const Row& r = rows.at(d);
    assert_int_equal(r.table, value);
    assert_true(std::abs(r.model - value) <= 0.005 * value);
    if (value < 1000) {  // no clipping at 1023: the noise averages out
      assert_true(std::abs(r.nominal_mean - value) < 0.02 * value + 2);
      assert_true(std::abs(r.robots_mean - value) < 0.03 * value + 3);
    } else {  // clipped at 1023: the mean is pulled down, not up
      assert_true(r.nominal_mean < value && r.nominal_mean > 900);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s path/to/khep-sim\n", argv[0]);
    return 2;
  }
  g_sim = argv[1];
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_ir_table)};
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
