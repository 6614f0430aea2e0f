// khepd's command line, run as a program: --help on every command exits 0;
// bad arguments and bad configuration files exit 2 with a message naming
// the option, file or field; a missing port is a runtime failure (1).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include "cmocka_cpp.hpp"

namespace {

std::string g_khepd;
std::string g_dir;

struct Result {
  int code;
  std::string out;  // stdout and stderr
};

Result Run(const std::string& args) {
  std::string capture = g_dir + "/out.txt";
  std::string cmd = g_khepd + " " + args + " >" + capture + " 2>&1";
  int status = std::system(cmd.c_str());
  std::ifstream in(capture);
  Result r{WIFEXITED(status) ? WEXITSTATUS(status) : -1,
           std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>())};
  return r;
}

void Expect(const std::string& args, int code, const char* message) {
  Result r = Run(args);
  if (r.code != code || r.out.find(message) == std::string::npos) {
    fail_msg("khepd %s: exit %d (want %d), output:\n%s\n(want \"%s\")", args.c_str(), r.code, code,
             r.out.c_str(), message);
  }
}

void Write(const std::string& path, const char* text) {
  std::ofstream f(path);
  f << text;
}

void test_help_everywhere(void** state) {
  (void)state;
  for (const char* cmd : {"", "run", "replay", "log", "log info", "log export"}) {
    Expect(std::string(cmd) + " --help", 0, "Usage");
  }
  Expect("run --help", 0, "--duration");
  for (const char* opt :
       {"--mode", "--start", "--task", "--kidnap", "--dead-sensor", "--stuck-sensor"}) {
    Expect("run --help", 0, opt);
  }
}

void test_usage_errors_exit_2(void** state) {
  (void)state;
  Expect("", 2, "A subcommand is required");
  Expect("fly", 2, "");
  Expect("run", 2, "give --port DEV or --sim");
  Expect("run --port /dev/null --sim", 2, "excludes");
  Expect("run --port /dev/null --fast", 2, "requires --sim");
  Expect("run --port /dev/null --baud 12345", 2, "--baud: 12345 is not a Khepera II rate");
  Expect("run --port /dev/null --protocol morse", 2, "--protocol: expected auto, binary or stock");
  Expect("run --port /dev/null --duration forever", 2, "--duration: 'forever'");
  Expect("run --port /dev/null --wall-limit -3s", 2, "--wall-limit");
  Expect("run --port /dev/null --status loud", 2, "loud");
  Expect("run --sim no-such-world", 2, "world 'no-such-world'");
  // Navigation and simulator options: refused before anything starts.
  Expect("run --sim --mode fastslam --out " + g_dir + "/n1", 2,
         "--mode: expected dead-reckoning, map-only, localise, baseline-2016 or slam, got "
         "'fastslam'");
  // Slam's mission: the mapping time needs its unit and a sane range; a
  // world for the nest; not with another map or another mode.
  for (const char* t : {"0s", "-5m", "300", "1e9m", "25h", "1.5s"}) {
    Expect(std::string("run --sim --mode slam --task mission --map-time ") + t + " --out " + g_dir +
               "/n1b",
           2, "--map-time: '");
  }
  Expect("run --sim --mode slam --task mission --map-time 300 --out " + g_dir + "/n1b", 2,
         "with its unit, s, m or h, from 1s to 24h");
  Expect("run --port /dev/null --mode slam --task mission", 2,
         "--mode slam --task mission maps the arena, then collects food: it needs a world for "
         "the start pose and the nest");
  Expect("run --sim --mode localise --map-time 5m --out " + g_dir + "/n1c", 2,
         "--map-time: the mapping time of --mode slam --task mission, not of --mode localise");
  Expect("run --sim --mode slam --task mission --map /no/such.yaml --out " + g_dir + "/n1d", 2,
         "--map");
  Expect("run --sim --start sideways --out " + g_dir + "/n2", 2,
         "--start: expected known or unknown, got 'sideways'");
  Expect("run --sim --task dance --out " + g_dir + "/n3", 2,
         "--task: expected mission, explore, wander or idle, got 'dance'");
  Expect("run --port /dev/null --mode map-only", 2,
         "--mode map-only maps from the simulator's true poses: it needs --sim");
  Expect("run --port /dev/null --mode localise", 2, "--mode localise needs a world with a map");
  Expect("run --port /dev/null --task mission", 2, "--task mission needs a world with a map");
  Expect("run --sim --mode dead-reckoning --start unknown --out " + g_dir + "/n4", 2,
         "--start unknown: global localisation needs the known map");
  Expect("run --sim --kidnap 30 --out " + g_dir + "/n5", 2, "--kidnap: '30' is not T:X,Y,THETA");
  Expect("run --sim --dead-sensor 9 --out " + g_dir + "/n6", 2,
         "--dead-sensor: 9 is not an IR sensor (0..7)");
  Expect("run --sim --stuck-sensor -1 --out " + g_dir + "/n7", 2,
         "--stuck-sensor: -1 is not an IR sensor (0..7)");
  Expect("run --port /dev/null --kidnap 1:0.5,0.5,0", 2, "requires --sim");
  Expect("run --sim --duration 10q --out " + g_dir + "/n8", 2,
         "--duration: '10q' is not a duration");
  Expect("replay", 2, "LOG is required");
  Expect("log", 2, "A subcommand is required");
  Expect("log info " + g_dir + "/none.klog", 2, g_dir.c_str());
  Write(g_dir + "/text.klog", "hello\n");
  Expect("log info " + g_dir + "/text.klog", 2, "not a .klog");
  Expect("replay " + g_dir + "/text.klog", 2, "not a .klog");
  Expect("log export " + g_dir + "/text.klog --csv --tum", 2,
         "exactly one of --csv, --tum and --mcap");
}

void test_config_errors_exit_2(void** state) {
  (void)state;
  std::string bad = g_dir + "/bad.yaml";
  Write(bad, "link:\n  buad: 9600\n");
  Expect("run --port /dev/null --config " + bad, 2,
         (bad + ": field 'link.buad': unknown key").c_str());
  Write(bad, "link:\n  baud: 300\n");
  Expect("run --port /dev/null --config " + bad, 2, (bad + ": field 'link.baud'").c_str());
  Write(bad, "drive: {mode: [1]}\n");
  Expect("run --port /dev/null --config " + bad, 2, "field 'drive.mode'");
  Write(bad, "robot: {wheel_base_mm: x}\n");
  Expect("run --port /dev/null --config " + bad, 2,
         "field 'robot.wheel_base_mm': expected a number");
  Write(bad, "link: {baud: 96\n");
  Expect("run --port /dev/null --config " + bad, 2, "not valid YAML");
  Expect("run --port /dev/null --config " + g_dir + "/missing.yaml", 2,
         "cannot open the config file");
  std::string world = g_dir + "/w.yaml";
  // khepd reads a world by the simulator's rules (khep::world): a world
  // without its map is refused before anything starts.
  Write(world, "robot: {wheel_base: 0.053}\n");
  Expect("run --port /dev/null --world " + world, 2, (world + ": field 'map': missing").c_str());
}

void test_runtime_failures_exit_1(void** state) {
  (void)state;
  Expect("run --port /dev/khep-no-such-port --out " + g_dir + "/r1", 1,
         "no such port /dev/khep-no-such-port");
  Expect("run --port /dev/null --out " + g_dir + "/r2", 1, "/dev/null is not a tty");
  // A second run into the same folder never overwrites its log.
  Expect("run --port /dev/null --out " + g_dir + "/r2", 2, "already holds a khepd.klog");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: test_khepd_cli PATH-TO-KHEPD\n");
    return 2;
  }
  g_khepd = argv[1];
  char dir[] = "/tmp/khep-cli-XXXXXX";
  if (!mkdtemp(dir)) return 2;
  g_dir = dir;
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_help_everywhere),
      cmocka_unit_test(test_usage_errors_exit_2),
      cmocka_unit_test(test_config_errors_exit_2),
      cmocka_unit_test(test_runtime_failures_exit_1),
  };
  int rc = cmocka_run_group_tests(tests, nullptr, nullptr);
  std::system(("rm -rf " + g_dir).c_str());
  return rc;
}
